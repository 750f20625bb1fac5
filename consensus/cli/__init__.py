"""The command line: ``etc-consensus info | simulate | reproduce | figure | sweep``.

* :mod:`~consensus.cli.commands` -- the parser and every subcommand;
* :mod:`~consensus.cli.distributed` -- the per-agent rules' options of ``simulate``;
* :mod:`~consensus.cli.sweep` -- ``sweep``: a sweep's table, in-process or on a cluster;
* :mod:`~consensus.cli.scheduler` -- ``--scheduler``: dask.distributed, imported only there;
* :mod:`~consensus.cli.budget` -- ``--max-wall`` and output paths checked before a run;
* :mod:`~consensus.cli.progress` -- the progress line on stderr (tqdm).

The top layer of the package: may import any of it. Bad input is one line and exit 2.
"""
