"""Former home of the DS baseline; it lives in :mod:`tunnelqp.baselines.ds` now."""

from tunnelqp.baselines.ds import DSController, DSStepInfo

__all__ = ["DSController", "DSStepInfo"]
