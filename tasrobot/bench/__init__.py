"""The figures ``make bench`` prints, each measured against bare MuJoCo in the same run."""
