"""Sweeps (issue 18): many variations of the paper's scenarios, run on a dask.distributed cluster, to
see how robust the paper's claims are.

    spec.py     the sweep file (schema, strict reader with file:line errors), its points, each
                point's resolved Scenario: every point is resolved before anything runs
    worker.py   what a dask worker runs for one point × variant (the library's run_job into a
                temporary folder; returns a small record, so no shared filesystem is needed)
    cluster.py  the LocalCluster or a remote scheduler; the check that every worker runs the same code
    records.py  DIR/points/<point_id>/<variant>/{run.json, summary.csv}, DIR/sweep.parquet built from them
    runner.py   plan → skip finished points → submit → write as they come back; grid, random, bisect
    report.py   per claim: the fraction of points where it holds, the worst point, the boundary; figures
"""
