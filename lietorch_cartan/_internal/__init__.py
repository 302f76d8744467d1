"""Private helpers shared by several packages (not public API): ``series`` (Taylor/Bernoulli
series and closed forms of the groups' functions near their singular points), ``small``
(fixed-size 3×3 products on the last axes), ``sweep`` (outward/inward passes over a
kinematic tree's levels)."""
