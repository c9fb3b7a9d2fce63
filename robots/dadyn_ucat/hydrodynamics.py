"""U-CAT's hydrodynamic parameters for the simulator.

Tags: [C] public U-CAT code (unvalidated), [L] literature, [E] engineering estimate (calibrated only
to the plausibility figures of sim-physics.md: forward speed 0.3–0.6 m/s). Added mass, drag areas
and strip-theory rotational drag are computed from the descriptor (:mod:`dadyn.sim.body`).
"""

from dadyn.sim.params import HydroParams

UCAT_HYDRO = HydroParams(
    rho=1000.0,  # [L] fresh-water pool
    buoyancy_ratio=1.0,  # [E] trimmed neutral
    bg=0.020,  # [E] CG 2 cm below CB: roll period ≈ 1.9 s; beats the Munk moment at speed
    inertia=(0.30, 0.40, 0.60),  # [C] (0.16–0.45, 0.30–0.47, 0.51–0.70) kg·m²
    drag_coefficients=(0.9, 1.1, 1.1),  # [E] Re ~ 1e5; surge 0.9 → 22 kg/m, agrees with [C] Xuu 22
    roll_drag=0.02,  # [E] bare-hull roll; the fins add blade-element damping
    linear_damping_time=(8.0, 4.0, 4.0, 2.0, 2.0, 2.0),  # [E] (m + A) / T
    thrust_coefficient=0.4,  # [E] C_T ≈ 0.5, calibrated: top speed ≈ 0.47 m/s (0.95 BL/s)
    advance_ratio_zero=3.0,  # [E] J₀ ≈ 2–4
    normal_force_coefficient=1.2,  # [L] flat plate normal to the flow
    fin_flexibility=0.3,  # [E] silicone fin, 0.3–1; low end keeps the pitch oscillation plausible
    servo_lag=0.04,  # [E] 20–50 ms
    pressure_port=(0.10, 0.0, 0.11),  # [E] top of the hull, forward of the centre
    pressure_coefficient=0.3,  # [E] partly facing the flow
)
