from sb3_trust.a3c.a3c import A3C, max_workers
from sb3_trust.a3c.policies import MlpPolicy, MultiInputPolicy
from sb3_trust.a3c.pool import WorkerError

__all__ = ["A3C", "MlpPolicy", "MultiInputPolicy", "WorkerError", "max_workers"]
