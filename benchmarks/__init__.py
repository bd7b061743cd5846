"""Speed and memory benchmarks (``make bench``); each ``bench_*.py`` has a ``main()`` that prints its figures."""
