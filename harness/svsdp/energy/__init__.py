"""Energy: the energy and load-hold figures of a run, and the comparison of the SvSDP with
the valve-controlled drive (paper section 8)."""
