"""The sensors of chapter 7's surrogate ARMAR-IIIb (thesis l. 2877-2977): the real arm, the
inbuilt FK, stereo vision and motion capture, with the free parameters that were calibrated
against Table 7.1.

The real recordings are not public, so the chapter runs on a surrogate of them:

- the *real arm* is `robots.armar3_real_arm(offsets, marker_shift)`: the nominal model whose
  encoders read q while the joints stand at q + offsets (the elbow's ~7 deg of l. 2977), with
  the wrist marker displaced;
- the *inbuilt FK* is the nominal model `armar3_left_arm`, predicting the point `fk_point` of
  the hand (in the frame of the hand body `wrist2`): the robot's kinematic model knows neither
  the offsets nor where the coloured marker really sits (l. 2909);
- *stereo vision* projects the real marker into `cam_left`/`cam_right` (pinhole, IMAGE_W x
  IMAGE_H pixels, the model's vertical field of view; cameras verging on the real wrist, placed
  by `robots.armar3.camera_poses`), adds Gaussian pixel noise `pixel_noise_px` to each image
  coordinate and, with probability `outlier_rate`, a gross detection error of `outlier_px`
  pixels in one camera; it triangulates (midpoint of the two rays: the error is largest along
  the depth axis, l. 2957); the head's static model gives the camera poses in the torso frame
  (the head has no joints here, so its calibration error would be one rigid transform, which
  the registration below removes);
- *motion capture* sees the real wrist marker and three torso markers (`mocap_torso_1..3`) in
  its own room frame with `mocap_noise_m` noise, expresses the wrist in the frame the three torso
  markers define, and is registered onto the vision globally over all data by the rigid
  least-squares fit of Besl and McKay (1992) (`register`, SciPy's `Rotation.align_vectors`),
  as l. 2911 describes. The registered motion capture is the ground truth.

The free parameters of the surrogate (SURROGATE) are calibrated so that Table 7.1 comes out
close to the thesis (see `simulation.calibration` and tests/test_armar_protocols.py); they are
calibration targets, not claims. `simulation` drives these sensors along the trials.
"""
from __future__ import annotations

import functools
import math

import numpy as np

import robots
from robots import armar3

IMAGE_W, IMAGE_H = 640, 480
FOCAL_PX = (IMAGE_H / 2) / math.tan(math.radians(armar3.CAMERA_FOVY) / 2)

# The surrogate's free parameters, calibrated against Table 7.1 (`simulation.calibration`).
SURROGATE = {
    "pixel_noise_px": 1.8,          # std of each image coordinate, both cameras
    "outlier_rate": 0.002,          # share of frames with a gross detection error
    "outlier_px": (3.0, 20.0),        # its size in one camera's image (uniform, random sign)
    "offsets_deg": armar3.REAL_OFFSETS_DEG,   # encoder offsets of the real arm
    "marker_shift_m": armar3.REAL_MARKER_SHIFT,  # real marker vs nominal, wrist2 frame
    "fk_point_m": (-0.112, -0.064, -0.078),  # the point the inbuilt FK predicts, wrist2 frame
    "head_jitter_deg": 0.5,          # per-frame error of the head's pose (see head_jitter)
    "head_offset_m": (0.024, 0.002, 0.054),  # error of the head's static model (translation)
    "head_tilt_deg": 0.0,            # ... and its tilt about the neck's x axis
    "mocap_noise_m": 0.0003,        # std per coordinate of a motion-capture marker
}
# Where the motion-capture room frame sees the torso: a rotation about z and a translation.
MOCAP_YAW_DEG, MOCAP_ORIGIN = 117.0, (2.10, -0.40, 1.05)


@functools.lru_cache(maxsize=4)
def real_arm(offsets_deg: tuple, marker_shift_m: tuple, site: str = "wrist_marker"):
    return robots.armar3_real_arm(np.radians(offsets_deg), np.asarray(marker_shift_m), site=site)


@functools.lru_cache(maxsize=4)
def inbuilt_fk(fk_point_m: tuple):
    """The nominal model whose site is the point the inbuilt FK predicts (wrist2 frame)."""
    nominal = robots.load(armar3.NAME, site="wrist_marker")
    current = np.array(nominal.spec.site("wrist_marker").pos, float)
    return robots.with_site_shift(nominal, "wrist_marker", np.asarray(fk_point_m) - current)


MIN_VERGENCE_DEG = 8.0


def in_view(Q: np.ndarray, min_deg: float = MIN_VERGENCE_DEG) -> np.ndarray:
    """Waypoints the head can look at: the nominal wrist marker is seen from the two cameras
    under at least MIN_VERGENCE_DEG (the cameras sit fixed on the head; far to the side the
    two rays become parallel and stereo breaks down)."""
    P = robots.load(armar3.NAME, site="wrist_marker").fk(Q)
    eyes = np.asarray(armar3.EYES_IN_HEAD) + robots.load(armar3.NAME).spec.body("head").pos
    half = np.array([armar3.STEREO_BASELINE / 2, 0.0, 0.0])
    a, b = P - (eyes - half), P - (eyes + half)
    cos = (a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))) >= min_deg


def project(P: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Pixel coordinates (n, 2) of points P (n, 3) in cameras of poses (n, 4, 4) (MuJoCo: the
    camera looks along -z, +x right, +y up); pinhole with FOCAL_PX, principal point at the
    image centre."""
    rel = np.einsum("nji,nj->ni", pose[:, :3, :3], P - pose[:, :3, 3])
    depth = -rel[:, 2]
    return np.column_stack([IMAGE_W / 2 + FOCAL_PX * rel[:, 0] / depth,
                            IMAGE_H / 2 - FOCAL_PX * rel[:, 1] / depth])


def triangulate(uv_left, uv_right, pose_left, pose_right) -> np.ndarray:
    """Midpoints (n, 3) of the closest points of the two viewing rays."""
    def ray(uv, pose):
        d = np.column_stack([(uv[:, 0] - IMAGE_W / 2) / FOCAL_PX,
                             -(uv[:, 1] - IMAGE_H / 2) / FOCAL_PX, -np.ones(len(uv))])
        return pose[:, :3, 3], np.einsum("nij,nj->ni", pose[:, :3, :3], d)

    return ray_midpoints(*ray(uv_left, pose_left), *ray(uv_right, pose_right))


def ray_midpoints(o1, d1, o2, d2) -> np.ndarray:
    """Midpoints (n, 3) of the shortest segments between the rays o1 + s d1 and o2 + t d2
    (origins and directions (n, 3), directions not parallel)."""
    w = o1 - o2
    a, b, c = (d1 * d1).sum(1), (d1 * d2).sum(1), (d2 * d2).sum(1)
    d, e = (d1 * w).sum(1), (d2 * w).sum(1)
    den = a * c - b * b
    s, t = (b * e - c * d) / den, (a * e - b * d) / den
    return 0.5 * (o1 + s[:, None] * d1 + o2 + t[:, None] * d2)


def head_model(prm: dict):
    """The head's static model as a map of torso points: the believed camera rig is the real one
    tilted by head_tilt_deg about the neck base's x axis and moved by head_offset_m, so a point
    triangulated at p is reported at R (p - neck) + neck + offset. The vision (and the ground
    truth registered onto it) live in this believed torso frame, the inbuilt FK in the model's."""
    neck = np.array(robots.load(armar3.NAME).spec.body("head").pos, float)
    a = math.radians(float(prm["head_tilt_deg"]))
    R = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)],
                  [0.0, math.sin(a), math.cos(a)]])
    off = np.asarray(prm["head_offset_m"], float)
    return lambda P: (P - neck) @ R.T + neck + off


def stereo_vision(rng, real, Q, P, prm) -> np.ndarray:
    """Triangulated marker positions (n, 3) from noisy pixel coordinates in both cameras."""
    poses = armar3.camera_poses(real, Q)
    uv = [project(P, poses[c]) for c in armar3.CAMERAS]
    n = len(P)
    for img in uv:
        img += rng.normal(0.0, float(prm["pixel_noise_px"]), img.shape)
    gross = np.flatnonzero(rng.random(n) < float(prm["outlier_rate"]))
    lo, hi = prm["outlier_px"]
    size = rng.uniform(lo, hi, len(gross)) * rng.choice([-1.0, 1.0], len(gross))
    cam, coord = rng.integers(0, 2, len(gross)), rng.integers(0, 2, len(gross))
    for c in (0, 1):
        sel = cam == c
        uv[c][gross[sel], coord[sel]] += size[sel]
    P_seen = triangulate(uv[0], uv[1], *(poses[c] for c in armar3.CAMERAS))
    return head_jitter(rng, P_seen, float(prm["head_jitter_deg"]))


def head_jitter(rng, P: np.ndarray, sigma_deg: float) -> np.ndarray:
    """The head moves to look at the hand, but its model is static: each frame the believed
    camera rig is off by a small random rotation about the neck base (rotation vector with
    sigma_deg per axis), which moves the reported point sideways to the line of sight."""
    from scipy.spatial.transform import Rotation

    neck = np.array(robots.load(armar3.NAME).spec.body("head").pos, float)
    rot = Rotation.from_rotvec(rng.normal(0.0, math.radians(sigma_deg), (len(P), 3)))
    return rot.apply(P - neck) + neck


def _frame_of(m1, m2, m3) -> np.ndarray:
    """(n, 3, 3) orthonormal frames (columns) defined by three markers: x towards m2, z normal
    to the plane of the three."""
    e1 = m2 - m1
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e3 = np.cross(e1, m3 - m1)
    e3 /= np.linalg.norm(e3, axis=1, keepdims=True)
    return np.stack([e1, np.cross(e3, e1), e3], axis=2)


def _mocap_room():
    c, s = math.cos(math.radians(MOCAP_YAW_DEG)), math.sin(math.radians(MOCAP_YAW_DEG))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.asarray(MOCAP_ORIGIN)


def motion_capture(rng, P_true: np.ndarray, noise_m: float) -> np.ndarray:
    """The wrist marker as the motion-capture software reports it: in the frame of the three
    torso markers, seen with noise in the room frame (not yet registered)."""
    G, g = _mocap_room()
    n = len(P_true)
    torso = [np.asarray(p) @ G.T + g + rng.normal(0.0, noise_m, (n, 3))
             for p in armar3.TORSO_MARKERS[:3]]
    wrist = P_true @ G.T + g + rng.normal(0.0, noise_m, (n, 3))
    F = _frame_of(*torso)
    return np.einsum("nji,nj->ni", F, wrist - torso[0])


def register(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of the rigid transform minimizing sum ||target - (R source + t)||^2 over
    corresponding points (n, 3) (Besl and McKay 1992 with known correspondences), by SciPy's
    `Rotation.align_vectors` on the centred sets."""
    from scipy.spatial.transform import Rotation

    ms, mt = source.mean(axis=0), target.mean(axis=0)
    rot, _ = Rotation.align_vectors(target - mt, source - ms)
    R = rot.as_matrix()
    return R, mt - R @ ms
