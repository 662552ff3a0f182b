"""MuJoCo modelling tools: a joint's parameters, its true linear model, the grey-box's
single-joint plant, altered and scaled copies (through twin.mjcf.editor)."""
