hello, not a model
