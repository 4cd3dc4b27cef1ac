"""Executors behind one interface (base.Executor): serial, the local process pool; `run_batch`."""
