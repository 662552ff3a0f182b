"""Bench procedures run on the twin the thesis's way (§4.5, §5.2-5.5)."""
