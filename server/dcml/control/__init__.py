"""Closing the loop: tracking controllers along a reference trajectory (`law.TrackingLaw`, the
one shape every consumer reads: the closed-loop simulation, Monte Carlo, the exported code)."""
