"""The error raised for an impossible model config or an input the model cannot take."""


class ModelConfigError(ValueError):
    """A model setting that cannot be built (the message names the setting and its value)."""
