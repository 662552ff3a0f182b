"""The main job: the exercise and the four stages of ``tasrobot demo``."""
