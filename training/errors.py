"""The project's error type. Library code raises subclasses of it (BvhError, DatasetError,
CacheError, ConfigError, CheckpointError, PriorError) with a message that names the file;
`python -m training` turns them into one-line exit messages."""


class MotionLabError(ValueError):
    pass
