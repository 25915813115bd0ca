"""Analysis: gait mechanics the solvers share (:mod:`.mechanics`), post-hoc summaries (:mod:`.summaries`), the
independent MuJoCo consistency check, the trial's baseline inverse dynamics, figures, reports and animations."""
