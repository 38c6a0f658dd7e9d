"""Studies on top of the library: they use :mod:`aofc_rt` and nothing in the library imports them.

- :mod:`aofc_rt.studies.r50`: the paper's R-50 scenario, its claims, maps and report;
- :mod:`aofc_rt.studies.jsbsim`: the controller on JSBSim aircraft, case by design (docs/jsbsim.md);
- :mod:`aofc_rt.studies.recipe`: the recipe's default law against the linear design on the
  project's aircraft set (docs/design-recipe.md, "The default law").

The Monte Carlo tool :mod:`aofc_rt.campaign` sits above them: its cases are the R-50 study's.
"""
