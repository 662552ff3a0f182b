"""Chapters 6-7: the spline planner, TRIM/SMOOTH, job files and the teach-and-replay host
programs."""
