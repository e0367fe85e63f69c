"""Analysis: the linear analysis of the drive (linearisation, poles, RGA, loop margins) and
its figures; the figures of runs in the paper's style and the reports of MCAP logs."""
