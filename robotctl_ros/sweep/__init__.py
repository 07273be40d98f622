"""Robustness studies: many runs of one scenario with sampled parameters (``robotctl sweep``).

:mod:`.plan` parses ``--vary KEY=DIST`` and gives each run its values (reproducibly, from the
sweep seed and the run's index alone); :mod:`.execute` runs chunks of runs (the compiled batch
where the scenario has one, else one run after the other) into table rows; :mod:`.table` streams
the rows to Parquet parts and resumes from them; :mod:`.engine` runs the chunks locally or on a
Dask cluster; :mod:`.report` writes ``sweep.md``, its figures and the worst runs' bags.
"""
