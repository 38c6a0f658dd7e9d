"""Studies on top of the library: they use :mod:`aofc_rt` and nothing in the library imports them.

- :mod:`aofc_rt.studies.recipe`: the recipe's default law against the linear design on the
  project's aircraft set (docs/design-recipe.md, "The default law").
"""
