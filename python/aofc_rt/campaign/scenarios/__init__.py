"""The built-in scenarios of :mod:`aofc_rt.campaign.scenario`: ``r50``, ``linear`` and ``jsbsim``."""
