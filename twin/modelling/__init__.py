"""MuJoCo modelling tools: a joint's parameters and linear model, altered and scaled copies."""
