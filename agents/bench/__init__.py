"""Benchmark commands (``autotamp bench ...``): each module has ``main(argv) -> int``."""
