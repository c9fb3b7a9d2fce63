"""Micro-CAT's hydrodynamic parameters for the simulator.

Tags: [L] literature, [E] engineering estimate (calibrated only to the plausibility figures of
sim-physics.md: forward speed 0.1–0.3 m/s). Added mass, drag areas and strip-theory rotational
drag are computed from the descriptor (:mod:`dadyn.sim.body`).
"""

from dadyn.sim.params import HydroParams

MICROCAT_HYDRO = HydroParams(
    rho=1000.0,  # [L] fresh-water tank
    buoyancy_ratio=1.0,  # [E] trimmed neutral
    bg=0.008,  # [E] CG 8 mm below CB: roll period ≈ 1.1 s
    inertia=(0.0019, 0.0027, 0.0040),  # [E] U-CAT's [C] figures scaled by mass × length²
    drag_coefficients=(1.4, 1.6, 1.6),  # [E] Re ~ 1e4, laminar: higher C_d than U-CAT
    roll_drag=6e-5,  # [E] U-CAT's scaled by ρ D L⁴
    linear_damping_time=(3.0, 1.5, 1.5, 0.8, 0.8, 0.8),  # [E] relatively more linear damping
    thrust_coefficient=0.4,  # [E] C_T ≈ 0.5, calibrated: top speed ≈ 0.25 m/s (1.6 BL/s)
    advance_ratio_zero=3.0,  # [E] J₀ ≈ 2–4
    normal_force_coefficient=1.2,  # [L] flat plate normal to the flow
    fin_flexibility=0.3,  # [E] silicone fin, 0.3–1; low end keeps the pitch oscillation plausible
    servo_lag=0.025,  # [E] small servos, 20–50 ms
    pressure_port=(0.03, 0.0, 0.045),  # [E] top of the hull, forward of the centre
    pressure_coefficient=0.3,  # [E] partly facing the flow
)
