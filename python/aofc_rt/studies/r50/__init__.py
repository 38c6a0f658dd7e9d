"""The paper's R-50 example as a study, on top of :mod:`aofc_rt.r50` (the plant and the paper's design).

Its modules: :mod:`.cases` (the scenario as named cases and one run per case), :mod:`.loop` (runs
through the compiled closed loop, for the campaign and the maps), :mod:`.evaluation` (a run's
numbers), :mod:`.claims` (the paper's claims, thresholds and judgement), :mod:`.runner` (runs on all
cores, progress bar), :mod:`.report` (JSON and Markdown), :mod:`.study` (all of their names in one
place), :mod:`.robustness` (maps), :mod:`.paper` (``python -m aofc_rt.studies.r50.paper``: figures and report)
and :mod:`.laws` (``python -m aofc_rt.studies.r50.laws``: the adaptation laws beyond the paper side
by side).
"""
