"""The report site of a run: the front page, a page per pair, pictures, run comparisons."""
