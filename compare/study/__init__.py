"""Parameter and Monte-Carlo studies of an NFA test on Dask (``nfa study``, ``docs/studies.md``).

One room per role: :mod:`.spec` reads and checks the study file, :mod:`.tasks` is the pure task
function of one parameter row, :mod:`.table` the streamed ``results.csv``, :mod:`.outdir` the
``--out`` directory, :mod:`.run` the Dask driver, :mod:`.summary` the figures and the HTML page,
:mod:`.cli` the command. Only :mod:`.run` imports Dask, so a study file can be checked without it.
"""
