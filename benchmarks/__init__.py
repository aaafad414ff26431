"""Side-by-side benchmark of the batched exact engine (``make bench``).

One run, the same seeded requests for every method; writes ``benchmarks/results.md`` and
``benchmarks/results.json``. See the README section "Performance" for what is measured and how.
Nothing here is imported by the library or the service.
"""
