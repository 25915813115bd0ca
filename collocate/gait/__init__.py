"""Gait: what is computed from a trial or a motion, below the problem layer — the :class:`~.mechanics.Motion`,
gait events and knee moments (:mod:`.mechanics`), the trial's reference kinematics, reactions and inverse
dynamics (:mod:`.reference`, :mod:`.baseline`), the foot path (:mod:`.foot_path`), the post-hoc analyses
(:mod:`.summaries`), the cues and the KAM change's attribution (:mod:`.cues`) and the trust checks (:mod:`.trust`)."""
