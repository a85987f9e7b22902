"""A pool of workers running batches of episodes, ROS-free: dispatch, retry, back-off, give-up."""
from .dispatch import RETRY_DELAY, Dispatcher, EpisodeError

__all__ = ['RETRY_DELAY', 'Dispatcher', 'EpisodeError']
