"""The numpy reference algorithms: the independent cross-checks and the fallback.

Written from the description alone (and, for the fallback, the symbolic model), never from
the generator: the recursive Newton–Euler chain that every model is checked against, the
regressor ``τ = Y π`` and the base parameters of identification, and the lambdified model
that computes where no C compiler works."""
