"""The evaluation runner: method x case pairs in parallel, resumable, summarised as tables."""
