"""Benchmarks behind ``dsh bench NAME``: each module has ``run(argv) -> int`` and prints its
figures beside a baseline measured in the same run."""
