"""Published reference values for cortical maps, and model-vs-biology rows.

References
----------
* Kaschube M, Schnabel M, Lowel S, Coppola DM, White LE, Wolf F (2010)
  Universality in the evolution of orientation columns in the visual cortex.
  Science 330:1113-1116.  Pinwheel density rho ~ pi per Lambda^2 in tree
  shrew, galago, cat and ferret.
* Stevens JLR, Law JS, Antolik J, Bednar JA (2013) Mechanisms for stable,
  robust, and adaptive development of orientation maps in the primary
  visual cortex.  J Neurosci 33:15747-15766.  GCAL model: rho = 3.146.
* Obermayer K, Blasdel GG (1993) Geometry of orientation and ocular
  dominance columns in monkey striate cortex.  J Neurosci 13:4114-4129.
  Macaque: OD/OR wavelength ratio ~ 6/5; linear zones ~ 50% of the area;
  iso-orientation lines cross OD borders near 90 deg; pinwheels lie near
  the centres of OD columns.
* Bartfeld E, Grinvald A (1992) Relationships between orientation-preference
  pinwheels, cytochrome oxidase blobs, and ocular-dominance columns in
  primate striate cortex.  PNAS 89:11905-11909.  Pinwheels near OD centres,
  orthogonal crossing of iso-orientation lines and OD borders.
"""

from __future__ import annotations

import math

#: Kaschube et al. (2010) pinwheel density per Lambda^2, species -> (mean, sd) over maps
#: (ferret: 82 maps); the model comparison draws them beside pi.
KASCHUBE_2010_RHO: dict[str, tuple[float, float]] = {
    "ferret": (3.12, 0.32), "tree shrew": (3.13, 0.18), "galago": (3.11, 0.26)}

#: Stevens, Law, Antolík & Bednar (2013) Fig. 9F: GCAL trained on elongated Gaussians at 100 %
#: contrast, the stability index of the map at each 1000 iterations against the final map
#: (iteration 20,000), mean of ten seeds.  Read off the figure (the authors' rendering in
#: Topographica's models/stevens.jn13/jn13_figures/templates/snapshots/fig09.png, one pixel
#: = 0.015 SI); panel E (25 %) gives the same curve within 0.03.  Iteration -> SI.
STEVENS_2013_GCAL_SI: dict[int, float] = dict(zip(range(1000, 20000, 1000), (
    0.26, 0.46, 0.55, 0.62, 0.65, 0.69, 0.71, 0.74, 0.76, 0.78,
    0.79, 0.81, 0.82, 0.84, 0.85, 0.87, 0.88, 0.90, 0.93)))

#: Stevens et al. (2013): the pinwheel density of the L model's map at 15 % contrast (their Fig. 3B,
#: 5.917; Fig. 3D plots 33 such runs), and the contrast at and below which L forms no map (Fig. 6D).
STEVENS_2013_L_RHO_15 = 5.917
STEVENS_2013_L_NO_MAP_CONTRAST = 10.0

#: measure key -> (reference value or None, how to read it, source)
REFERENCES: dict[str, tuple[float | None, str, str]] = {
    "pinwheel_density_per_hypercolumn": (
        math.pi, "rho ~ pi (GCAL model: 3.146, Stevens et al. 2013)",
        "Kaschube et al. 2010, Science 330:1113"),
    "od_or_wavelength_ratio": (
        6.0 / 5.0, "Lambda_OD / Lambda_OR ~ 6/5 in macaque",
        "Obermayer & Blasdel 1993, J Neurosci 13:4114"),
    "linear_zone_fraction": (
        0.5, "~50% of the area in linear zones (macaque)",
        "Obermayer & Blasdel 1993, J Neurosci 13:4114"),
    "crossing_angle_mean_deg": (
        90.0, "concentrated near 90 deg (chance: uniform, mean 45 deg)",
        "Obermayer & Blasdel 1993; Bartfeld & Grinvald 1992, PNAS 89:11905"),
    "crossing_angle_fraction_above_60deg": (
        None, "well above chance (1/3) in macaque",
        "Obermayer & Blasdel 1993; Bartfeld & Grinvald 1992, PNAS 89:11905"),
    "pinwheel_od_distance_ratio_to_chance": (
        None, "> 1: pinwheels near OD column centres (1 = chance)",
        "Bartfeld & Grinvald 1992, PNAS 89:11905; Obermayer & Blasdel 1993"),
}


def _model_values(stats: dict) -> dict[str, float | None]:
    pw, od, ca, zones = (stats.get(k) or {} for k in ("pinwheels", "od", "crossing_angles", "zones"))
    pos = stats.get("pinwheel_od_position") or {}
    return {
        "pinwheel_density_per_hypercolumn": pw.get("density_per_hypercolumn"),
        "od_or_wavelength_ratio": od.get("od_or_wavelength_ratio"),
        "linear_zone_fraction": zones.get("linear_zone_fraction"),
        "crossing_angle_mean_deg": ca.get("mean_deg"),
        "crossing_angle_fraction_above_60deg": ca.get("fraction_above_60deg"),
        "pinwheel_od_distance_ratio_to_chance": pos.get("ratio_to_chance"),
    }


def compare_with_biology(stats: dict) -> list[dict]:
    """Rows ``{measure, model, reference, reference_note, source, difference}``.

    ``stats`` is the dict of :func:`cortexsim.analysis.analyse_map`.
    ``difference = model - reference`` where both are numbers, else None
    (a measure the map does not define, e.g. OD statistics without an OD
    map, has model None).
    """
    rows = []
    for measure, model in _model_values(stats).items():
        ref, note, source = REFERENCES[measure]
        diff = None if (model is None or ref is None) else float(model - ref)
        rows.append({"measure": measure, "model": None if model is None else float(model),
                     "reference": ref, "reference_note": note, "source": source, "difference": diff})
    return rows
