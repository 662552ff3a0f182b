"""The MJCF's reader: where the model lives, its named numerics, its code ranges."""
