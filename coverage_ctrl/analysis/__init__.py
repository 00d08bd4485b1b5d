"""Reading runs: claims, metrics, CVT classification, audits of robot logs and the
finite-difference references."""
