"""The disturbance margin of case 1, as modules of ``scripts/margin.py`` (the command line):

- :mod:`.runs`: the scenario at an amplitude and the batched runs (:class:`~.runs.Point`);
- :mod:`.criteria`: whether a run passes (survives, or survives and tracks);
- :mod:`.search`: the grid and the batched bisection (:class:`~.search.Margin`);
- :mod:`.table`: the Markdown table and the plain facts of a search;
- :mod:`.figure`: the figure of every run against the amplitude;
- :mod:`.report`: the Markdown report (method, machine, kept sections of an earlier report).

``scripts/`` is not a package: the script puts its own folder on ``sys.path`` and imports this
one by name, so the modules import each other relatively.
"""
