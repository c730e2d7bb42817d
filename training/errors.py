"""The project's error type. Library code raises subclasses of it (BvhError, DatasetError,
CacheError, ConfigError, CheckpointError, PriorError, NonFiniteError) with a message that
names the file; `python -m training` turns them into one-line exit messages."""


class MotionLabError(ValueError):
    pass


class NonFiniteError(MotionLabError):
    """A NaN or infinity where a file or a result needs finite numbers. The message names
    what held it and where: `walk.bvh: frame 12, joint Neck (Zrotation) is NaN` (frames
    counted from 1, as the app's playback bar counts them), or a JSON document's key path,
    `public/models/manifest.json: models[2].metrics.mse is NaN`."""
