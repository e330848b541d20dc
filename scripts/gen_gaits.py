#!/usr/bin/env python3
"""Writes configs/scenarios/gait-*.json: the paper's section 4 robots and gaits.

The robots' dimensions come from the paper (MODEL.md "Robot scenarios"); the force
and motion profiles, the bristle spacing and the number of cycles are choices made
here (the paper does not publish them) and are stated in each file's description.
Edit this script and rerun it (python3 scripts/gen_gaits.py) rather than editing
the JSON by hand, so the nine files stay consistent. Standard library only.
"""
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "configs", "scenarios")

GAMMA_MM_S = 0.001  # Table 1's characteristic velocity of the friction law (eq. 2)
GAMMA_TEXT = (
    " Contact and friction exactly as Table 1 writes them (eq. 1 and 2: characteristic "
    "velocity 0.001 mm/s, sat() with its corners, the damping on in full at touch-down), "
    "with the integrator locating every touch-down, lift-off, clamp and stick-slip "
    "switch as an event (simulation.contact_events). The 0.1 mm/s law with rounded "
    "corners these runs used before is one --set away (contact.characteristic_velocity_mm_s"
    "=0.1, contact.friction_corner_rounding=0.2); the section 4 studies of foxtail "
    "reproduce (configs/paper/, compare_law) report both.")
MATERIAL = {"name": "PLA", "density_kg_m3": 1240.0, "youngs_modulus_mpa": 3500.0,
            "damping_ratio": 0.03}
CONTACT = {"ground_stiffness_n_per_m": 10000.0, "ground_damping_n_s_per_m": 75.0,
           "mu_k": 0.4, "characteristic_velocity_mm_s": GAMMA_MM_S}
PERIOD_S = 2.0      # one gait cycle
CYCLES = 3          # cycles per run
THETA_REF_DEG = 15.0
N_LINKS = 5
BODY_H_MM = 8.5
THICK_MM = 2.0


def bristle(name, segment, x_mm, y_mm, side, length_mm=15.0):
    return {"name": name, "segment": segment, "anchor_mm": [round(x_mm, 6), round(y_mm, 6)],
            "side": side, "length_mm": round(length_mm, 6), "theta_ref_deg": THETA_REF_DEG,
            "n_links": N_LINKS, "initial": "static_neutral"}


def row(segment, width_mm, n, y_mm, side, prefix, lengths=None, start=0):
    """n bristles evenly spaced along a segment of the given width (rear first)."""
    out = []
    for i in range(n):
        x = -width_mm / 2 + width_mm * (i + 0.5) / n
        L = lengths[i] if lengths else 15.0
        out.append(bristle(f"{prefix}{start + i + 1}", segment, x, y_mm, side, L))
    return out


def simulation(extra=None):
    s = {"duration_s": PERIOD_S * CYCLES, "sample_interval_s": 0.01, "gait_period_s": PERIOD_S,
         # the integrator's defaults, spelled out so `--set` can tighten them
         "rtol": 1e-5, "atol_angle_rad": 1e-7, "atol_position_m": 1e-9,
         "atol_rate_rad_s": 1e-5, "atol_velocity_m_s": 1e-7}
    s.update(extra or {})
    return s


def walls(pipe_mm):
    return {"lower_mm": {"constant": 0.0}, "upper_mm": {"constant": pipe_mm}}


def free_root(pipe_mm, x="free", y="free"):
    return {"x": x, "y": y, "rotation": "free", "initial_x_mm": 0.0,
            "initial_y_mm": pipe_mm / 2, "initial_rotation_deg": 0.0}


def basic_robot(lengths=None):
    """Paper section 4.1: one 31.5 x 8.5 x 2 mm body, 8 lower and 8 upper bristles."""
    segs = [{"name": "body", "width_mm": 31.5, "height_mm": BODY_H_MM, "thickness_mm": THICK_MM}]
    br = row("body", 31.5, 8, -BODY_H_MM / 2, "lower", "L", lengths) + \
        row("body", 31.5, 8, BODY_H_MM / 2, "upper", "U", lengths)
    return segs, br


BASIC_TEXT = ("The basic robot of the paper's section 4.1: a 31.5 x 8.5 x 2 mm PLA body "
              "(mass and inertia from the dimensions and density), 8 bristles on its lower "
              "edge and 8 on its upper edge (5 links, theta_ref 15 deg), evenly spaced along "
              "x (the paper does not give the spacing: x_i = -15.75 + 31.5 (i - 0.5) / 8 mm, "
              "bristle 1 at the rear), inside a %g mm pipe, every bristle starting in its "
              "neutral static equilibrium. ")


def scenario(description, segments, root, bristles, joints=None, wall=None, sim=None):
    s = {"description": description + GAMMA_TEXT, "material": MATERIAL, "contact": CONTACT,
         "gravity_m_s2": 9.81, "segments": segments, "root": root}
    if joints:
        s["joints"] = joints
    s["bristles"] = bristles
    s["walls"] = wall or walls(34.0)
    s["simulation"] = sim or simulation()
    return s


def pulse(peak, rise, hold, fall, base=0.0, delay=0.0, period=PERIOD_S):
    return {"pulse": {"base": base, "peak": peak, "delay_s": delay, "rise_s": rise,
                      "hold_s": hold, "fall_s": fall, "period_s": period}}


def write(name, s):
    path = os.path.join(OUT, name)
    with open(path, "w") as f:
        json.dump(s, f, indent=2)
        f.write("\n")
    print("wrote", os.path.relpath(path))


# 1. Horizontal external force (paper 4.1.1, figure 21).
H_PEAK_N = 0.4
for direction, sign, fname in [("forward", 1.0, "gait-horizontal-force.json"),
                               ("backward", -1.0, "gait-horizontal-force-backward.json")]:
    segs, br = basic_robot()
    text = BASIC_TEXT % 34 + (
        "Paper section 4.1.1 (figure 21): a short horizontal force pulse (a tap) pushes the "
        "body %s once per 2 s cycle: %+g N peak, a 5 ms quintic rise and a 5 ms fall, then "
        "rest (choice: the paper does not publish its force profile). The peak lies between "
        "the sliding thresholds of the 16 tips (about 0.20 N forward, 0.76 N backward), so "
        "the forward tap slides the robot and the backward one does not. The tap is short "
        "because the 0.66 g body is light: any force held above the forward threshold "
        "accelerates it freely (0.22 N held for 0.3 s slides it about 0.7 m)." %
        (direction, sign * H_PEAK_N))
    root = free_root(34.0, x={"force_n": pulse(sign * H_PEAK_N, 0.005, 0.0, 0.005)})
    write(fname, scenario(text, segs, root, br))

# 2. Vertical external force (paper 4.1.2, figures 22, 23).
V_AMP_N = 0.3
segs, br = basic_robot()
text = BASIC_TEXT % 34 + (
    "Paper section 4.1.2 (figures 22, 23): a vertical force on the body alternates up and "
    "down, F_y = %g sin(2 pi t / 2 s) N (choice), pressing the upper then the lower bristles; "
    "x, y and rotation are free." % V_AMP_N)
root = free_root(34.0, y={"force_n": {"sine": {"amplitude": V_AMP_N, "period_s": PERIOD_S}}})
write("gait-vertical-force.json", scenario(text, segs, root, br))

# 3. Pipe-height change (paper 4.1.3, figures 24, 25).
SQUEEZE_MM = 2.0
GRADED = [17.0] + [13.0 + 4.0 * k / 6 for k in range(7)]
for kind, lengths, fname in [("uniform", None, "gait-pipe-height-uniform.json"),
                             ("graded", GRADED, "gait-pipe-height-graded.json")]:
    segs, br = basic_robot(lengths)
    lens = "all 15 mm" if lengths is None else (
        "bristle 1 (rear) and 8 (front) 17 mm, bristles 2..8 rising arithmetically from 13 mm "
        "to 17 mm (%s mm), the same on both sides" % ", ".join("%.3f" % v for v in GRADED))
    text = BASIC_TEXT % 34 + (
        "Paper section 4.1.3 (figures 24, 25), %s bristles: %s. Both walls move in by %g mm "
        "and back once per 2 s cycle (pipe 34 -> %g -> 34 mm: a 0.7 s quintic squeeze, 0.3 s "
        "hold, 0.7 s release, 0.3 s rest; choice). The body is free in x, y and rotation." %
        (kind, lens, SQUEEZE_MM, 34 - 2 * SQUEEZE_MM))
    wall = {"lower_mm": pulse(SQUEEZE_MM, 0.7, 0.3, 0.7),
            "upper_mm": pulse(34.0 - SQUEEZE_MM, 0.7, 0.3, 0.7, base=34.0)}
    write(fname, scenario(text, segs, free_root(34.0), br, wall=wall))


# 4 and 7. Inchworm (paper 4.2.1, figures 26, 27) and the heavy inchworm (section 5, 35, 36).
def inchworm(pipe_mm, mass_scale):
    segs = [{"name": name, "width_mm": 14.0, "height_mm": BODY_H_MM, "thickness_mm": THICK_MM,
             "mass_scale": mass_scale} for name in ("rear", "front")]
    br = row("rear", 14.0, 4, -BODY_H_MM / 2, "lower", "L") + \
        row("front", 14.0, 4, -BODY_H_MM / 2, "lower", "L", start=4) + \
        row("rear", 14.0, 4, BODY_H_MM / 2, "upper", "U") + \
        row("front", 14.0, 4, BODY_H_MM / 2, "upper", "U", start=4)
    joints = [{"parent": "rear", "child": "front", "kind": "prismatic",
               "parent_anchor_mm": [7.0, 0.0], "child_anchor_mm": [-7.0, 0.0],
               "motion": {"prescribed": pulse(4.0, 0.8, 0.2, 0.8, base=1.0)}, "initial": 1.0}]
    return segs, br, joints


INCH_TEXT = (
    "The inchworm robot of the paper's section 4.2.1: two 14 x 8.5 x 2 mm PLA segments "
    "(rear = the reference body), each with 4 lower and 4 upper bristles (5 links, "
    "theta_ref 15 deg, 15 mm) evenly spaced along the segment (choice), joined by a "
    "prismatic link along the rear segment's x axis whose gap d_B(t) (front edge of the rear "
    "segment to rear edge of the front one) is prescribed: 1 mm at rest, opened to 4 mm by "
    "a 0.8 s quintic ramp, held 0.2 s, closed over 0.8 s, rest 0.2 s, once per 2 s cycle "
    "(choice). Bristles are numbered rear to front: 1..4 on the rear segment, 5..8 on the "
    "front one. ")
segs, br, joints = inchworm(34.0, 1.0)
write("gait-inchworm.json", scenario(
    INCH_TEXT + "Pipe 34 mm, every bristle starting in its neutral static equilibrium.",
    segs, free_root(34.0), br, joints=joints))
HEAVY_SCALE = 80.0
HEAVY_Y_MM = 13.4
segs, br, joints = inchworm(32.0, HEAVY_SCALE)
root = free_root(32.0)
root["initial_y_mm"] = HEAVY_Y_MM
write("gait-inchworm-heavy.json", scenario(
    INCH_TEXT + "The heavy case of the paper's section 5 (figures 35, 36), in a 32 mm pipe "
    "with both segments %g times heavier (mass_scale on mass and inertia; the paper's x80). "
    "The body starts at y = %g mm, below the pipe's middle, where the lower minus upper "
    "normal forces of the single-bristle neutral force-gap curve come closest to carrying "
    "the weight; every bristle starts in its neutral static equilibrium at its own gap. "
    "In this model the lower bristles cannot carry x80: within the first 0.1 s they fold, "
    "the robot pitches nose-down by about 23 deg until the front segment's lower corner "
    "rests on the wall (the segments' corners touch the walls, simulation.body_wall_contact), "
    "lurching about 4 mm forward as it falls; it then crawls about 0.14 mm per cycle. "
    "x40 (set segments[*].mass_scale to 40 and root.initial_y_mm to 14.6) walks without "
    "touching: 2.84, 1.07, 0.65 mm in three cycles." %
    (HEAVY_SCALE, HEAVY_Y_MM),
    segs, root, br, joints=joints, wall=walls(32.0)))

# 5. Phase-difference (paper 4.2.2, figures 28-31).
SUB_DEG = 4.0
segs = [{"name": "main", "width_mm": 36.0, "height_mm": BODY_H_MM, "thickness_mm": THICK_MM},
        {"name": "sub_upper", "width_mm": 36.0, "height_mm": 1.0, "thickness_mm": THICK_MM},
        {"name": "sub_lower", "width_mm": 36.0, "height_mm": 1.0, "thickness_mm": THICK_MM}]
yj = BODY_H_MM / 2 + 0.5
joints = [{"parent": "main", "child": "sub_upper", "kind": "revolute",
           "parent_anchor_mm": [-18.0, yj], "child_anchor_mm": [-18.0, 0.0],
           "motion": {"prescribed": pulse(SUB_DEG, 1.0, 0.0, 1.0)}},
          {"parent": "main", "child": "sub_lower", "kind": "revolute",
           "parent_anchor_mm": [-18.0, -yj], "child_anchor_mm": [-18.0, 0.0],
           "motion": {"prescribed": pulse(-SUB_DEG, 1.0, 0.0, 1.0)}}]
br = row("sub_lower", 36.0, 8, -0.5, "lower", "L") + row("sub_upper", 36.0, 8, 0.5, "upper", "U")
write("gait-phase-difference.json", scenario(
    "The phase-difference robot of the paper's section 4.2.2: a 36 x 8.5 x 2 mm PLA main "
    "body (the reference body) with a 36 x 1 x 2 mm sub-body along its upper and its lower "
    "edge, each carrying 8 bristles (5 links, theta_ref 15 deg, 15 mm, evenly spaced, "
    "bristle 1 at the rear), in a 34 mm pipe. The central bar of the paper's figure 29 is "
    "modelled by its effect: each sub-body is hinged at its rear end to the main body and "
    "the bar, pushed by the linear motor, swings its front end outward. A bar stroke s at "
    "the front end (36 mm from the hinge) maps to the joint angle theta_Sub = asin(s / 36 mm), "
    "counter-clockwise for the upper sub-body and clockwise for the lower one (figure 29b, "
    "both sides move together). theta_Sub is prescribed: 0 -> %g deg (s = %.2f mm) over 1 s "
    "and back over 1 s by quintic ramps, once per 2 s cycle (choice). The main body is free "
    "in x, y and rotation; every bristle starts in its neutral static equilibrium." %
    (SUB_DEG, 36 * __import__("math").sin(__import__("math").radians(SUB_DEG))),
    segs, free_root(34.0), br, joints=joints))

# 6. Carangiform (paper 4.2.3, figures 32-34).
N_SEG = 8
BEND_DEG = 6.0
segs = [{"name": "s%d" % (i + 1), "width_mm": 3.6, "height_mm": BODY_H_MM,
         "thickness_mm": THICK_MM} for i in range(N_SEG)]
joints = [{"parent": "s%d" % i, "child": "s%d" % (i + 1), "kind": "revolute",
           "parent_anchor_mm": [1.8, 0.0], "child_anchor_mm": [-1.8, 0.0],
           "motion": {"prescribed": {"sine": {"amplitude": BEND_DEG, "period_s": PERIOD_S,
                                              "phase_deg": -360.0 * i / N_SEG}}}}
          for i in range(1, N_SEG)]
br = []
for i in range(N_SEG):
    br.append(bristle("L%d" % (i + 1), "s%d" % (i + 1), 0.0, -BODY_H_MM / 2, "lower"))
for i in range(N_SEG):
    br.append(bristle("U%d" % (i + 1), "s%d" % (i + 1), 0.0, BODY_H_MM / 2, "upper"))
write("gait-carangiform.json", scenario(
    "The carangiform robot of the paper's section 4.2.3: 8 PLA segments of 3.6 x 8.5 x 2 mm "
    "in a row (s1 at the rear is the reference body), joined at their shared edges by "
    "revolute joints, one lower and one upper bristle (5 links, theta_ref 15 deg, 15 mm) at "
    "the middle of each segment's edge, in a 34 mm pipe. The joint angles are a travelling "
    "bend, theta_Loco,i(t) = %g sin(2 pi t / 2 s - 2 pi (i - 1) / 8) deg for the joint "
    "between s_i and s_(i+1) (choice: one wavelength over the body, travelling from the rear "
    "to the front); s1 is free in x, y and rotation and every bristle starts in its neutral "
    "static equilibrium." % BEND_DEG,
    segs, free_root(34.0), br, joints=joints))
