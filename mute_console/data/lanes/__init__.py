"""Shipping lanes: 33 CFR 167 traffic separation schemes, completed into one corridor.

The shared excerpt (``lanes/cfr167_excerpts.json``) has the Juan de Fuca
schemes (167.1311, 167.1313, 167.1314) complete, but only parts (a)-(f) of the
Haro Strait / Boundary Pass scheme (167.1331, nothing north of 48.49 N) and of
the Strait of Georgia scheme (167.1332, nothing north of 49.06 N). This module

1. builds the known pieces as polygons in UTM 10N (lanes from their outer line
   and the separation-zone edge, separation zones, precautionary areas);
2. completes the lanes beside the two separation zones whose lanes are missing
   (167.1331(f), 167.1332(f)) by offsetting the zone edge by the lane width
   measured where the lane meets the adjoining precautionary area;
3. joins the junction of 167.1311/1313/1314 with the convex hull of the
   adjoining lane ends (its own definition, 167.1312, is not in the excerpt);
4. fills the two gaps (Vancouver -> Strait of Georgia scheme; Strait of
   Georgia scheme -> Boundary Pass -> Haro Strait) with a least-cost path
   through deep water on the bathymetry grid, smoothed, buffered to the scheme
   width and clipped to the sea;
5. assembles the OUTBOUND centreline (Vancouver -> sea) through the centres of
   the outbound lanes.

Modules: :mod:`.settings` (lanes file, :class:`LaneSettings`, the berth),
:mod:`.centreline` (:class:`Centreline`, along-track helpers), :mod:`.model`
(:class:`ShippingLanes` and its pieces, JSON form), :mod:`.cfr` (33 CFR 167
sections to polygons: steps 1-3), :mod:`.shapes` (polygon and polyline helpers),
:mod:`.gaps` (deep-water gap paths: step 4), :mod:`.build` (assembly, step 5, and
the cache: :func:`load_lanes`). ``docs/data.md`` describes every step and parameter.
"""
