"""The MJCF's reader and its one editor: where the model lives, its named numerics, its code
ranges, and named changes on an MjSpec (editor.py)."""
