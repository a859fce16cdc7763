//! Euler angles in every Tait-Bryan order, to and from unit quaternions.
//!
//! Convention (BVH's): the order lists the axes as they appear in a joint's CHANNELS line, and
//! the rotation is the intrinsic product in that order, `R = R_a(θa) · R_b(θb) · R_c(θc)` acting
//! on column vectors. `CHANNELS Zrotation Xrotation Yrotation` is therefore `Rz · Rx · Ry`.
//! Written by hand (not glam's `EulerRot`) so that the decomposition stays accurate near gimbal
//! lock: the middle angle comes from `atan2`, not `asin`.

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The unit vector along this axis.
    pub fn unit(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        }
    }

    /// The axis with index 0, 1 or 2.
    pub fn from_index(i: usize) -> Axis {
        match i {
            0 => Axis::X,
            1 => Axis::Y,
            _ => Axis::Z,
        }
    }
}

/// One of the six Tait-Bryan orders, named by the order the rotations are applied in a product.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum EulerOrder {
    /// `Rx · Ry · Rz`
    Xyz,
    /// `Rx · Rz · Ry`
    Xzy,
    /// `Ry · Rx · Rz`
    Yxz,
    /// `Ry · Rz · Rx`
    Yzx,
    /// `Rz · Rx · Ry`
    Zxy,
    /// `Rz · Ry · Rx`
    Zyx,
}

impl EulerOrder {
    /// Every order, for tests and exhaustive checks.
    pub const ALL: [EulerOrder; 6] = [
        EulerOrder::Xyz,
        EulerOrder::Xzy,
        EulerOrder::Yxz,
        EulerOrder::Yzx,
        EulerOrder::Zxy,
        EulerOrder::Zyx,
    ];

    /// The three axes in product order.
    pub fn axes(self) -> [Axis; 3] {
        use Axis::*;
        match self {
            EulerOrder::Xyz => [X, Y, Z],
            EulerOrder::Xzy => [X, Z, Y],
            EulerOrder::Yxz => [Y, X, Z],
            EulerOrder::Yzx => [Y, Z, X],
            EulerOrder::Zxy => [Z, X, Y],
            EulerOrder::Zyx => [Z, Y, X],
        }
    }

    /// The order whose product runs over `axes`; `None` if an axis repeats.
    pub fn from_axes(axes: [Axis; 3]) -> Option<EulerOrder> {
        EulerOrder::ALL.into_iter().find(|o| o.axes() == axes)
    }

    /// Three letters such as "ZXY".
    pub fn name(self) -> &'static str {
        match self {
            EulerOrder::Xyz => "XYZ",
            EulerOrder::Xzy => "XZY",
            EulerOrder::Yxz => "YXZ",
            EulerOrder::Yzx => "YZX",
            EulerOrder::Zxy => "ZXY",
            EulerOrder::Zyx => "ZYX",
        }
    }
}

/// The quaternion of the rotation `angle` radians about `axis`.
pub fn axis_rotation(axis: Axis, angle: f64) -> DQuat {
    DQuat::from_axis_angle(axis.unit(), angle)
}

/// Composes Euler angles (radians, in the order's axis order) into a unit quaternion.
pub fn euler_to_quat(order: EulerOrder, angles: [f64; 3]) -> DQuat {
    let [a, b, c] = order.axes();
    axis_rotation(a, angles[0]) * axis_rotation(b, angles[1]) * axis_rotation(c, angles[2])
}

/// Below this |cos(middle angle)| the first and last axes coincide (gimbal lock) and the last
/// angle is set to zero; 1e-12 is far below any angle a motion file can express in degrees.
const GIMBAL_EPS: f64 = 1e-12;

/// Decomposes a unit quaternion into Euler angles (radians) for `order`.
///
/// The middle angle lies in [-π/2, π/2], the others in (-π, π]; at gimbal lock the last angle
/// is zero. `euler_to_quat(order, quat_to_euler(order, q))` equals `q` up to sign.
pub fn quat_to_euler(order: EulerOrder, q: DQuat) -> [f64; 3] {
    let m = DMat3::from_quat(q.normalize());
    // r(row, col) in the usual mathematical indexing; glam stores columns.
    let r = |row: usize, col: usize| m.col(col)[row];
    let [ai, aj, ak] = order.axes();
    let (i, j, k) = (ai.index(), aj.index(), ak.index());
    // +1 for the cyclic orders XYZ, YZX, ZXY; -1 for the others.
    let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    let sin_b = s * r(i, k);
    let cos_b = (r(i, i) * r(i, i) + r(i, j) * r(i, j)).sqrt();
    let b = sin_b.atan2(cos_b);
    if cos_b > GIMBAL_EPS {
        let a = (-s * r(j, k)).atan2(r(k, k));
        let c = (-s * r(i, j)).atan2(r(i, i));
        [a, b, c]
    } else {
        // R = Ri(a) Rj(b) with c = 0: take a from R · Rj(-b) = Ri(a).
        let rem = m * DMat3::from_quat(axis_rotation(aj, -b));
        let e = |row: usize, col: usize| rem.col(col)[row];
        let a = (s * e(k, j)).atan2(e(j, j));
        [a, b, 0.0]
    }
}

/// The angle in radians between two rotations (0 when they are equal, whatever the signs).
pub fn angle_between(a: DQuat, b: DQuat) -> f64 {
    // atan2 of the relative rotation's vector and scalar parts stays accurate near zero,
    // where acos(dot) loses half the digits.
    let r = a.normalize().conjugate() * b.normalize();
    2.0 * r.xyz().length().atan2(r.w.abs())
}

/// Flips each quaternion whose dot with its predecessor is negative, so that interpolating
/// between neighbours never takes the long way round (every exporter calls this).
pub fn make_hemisphere_consistent(quats: &mut [DQuat]) {
    for i in 1..quats.len() {
        if quats[i - 1].dot(quats[i]) < 0.0 {
            quats[i] = -quats[i];
        }
    }
}

/// Spherical interpolation that always takes the short way.
pub fn slerp_short(a: DQuat, b: DQuat, t: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, t).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: DQuat, b: DQuat) -> bool {
        angle_between(a, b) < 1e-9
    }

    #[test]
    fn hand_computed_cases() {
        // Rz(90°) maps x to y.
        let q = euler_to_quat(EulerOrder::Zxy, [FRAC_PI_2, 0.0, 0.0]);
        assert!((q * DVec3::X - DVec3::Y).length() < 1e-12);
        // Rz(90°)·Rx(90°) applied to y: Rx takes y to z, Rz leaves z alone.
        let q = euler_to_quat(EulerOrder::Zxy, [FRAC_PI_2, FRAC_PI_2, 0.0]);
        assert!((q * DVec3::Y - DVec3::Z).length() < 1e-12);
        // ... and applied to z: Rx takes z to -y, Rz takes -y to x.
        assert!((q * DVec3::Z - DVec3::X).length() < 1e-12);
        // Ry(90°)·Rz(90°) on x: Rz gives y, Ry leaves y.
        let q = euler_to_quat(EulerOrder::Yzx, [FRAC_PI_2, FRAC_PI_2, 0.0]);
        assert!((q * DVec3::X - DVec3::Y).length() < 1e-12);
        // Known decomposition: 30° about z then 45° about x (ZXY) comes back as the same angles.
        let angles = [30f64.to_radians(), 45f64.to_radians(), -20f64.to_radians()];
        for order in EulerOrder::ALL {
            let back = quat_to_euler(order, euler_to_quat(order, angles));
            for (x, y) in back.iter().zip(angles) {
                assert!((x - y).abs() < 1e-12, "{order:?}: {back:?} vs {angles:?}");
            }
        }
    }

    #[test]
    fn gimbal_lock_round_trips() {
        for order in EulerOrder::ALL {
            for b in [FRAC_PI_2, -FRAC_PI_2] {
                let q = euler_to_quat(order, [0.7, b, -0.4]);
                let back = quat_to_euler(order, q);
                assert!(close(euler_to_quat(order, back), q), "{order:?} {back:?}");
                assert_eq!(back[2], 0.0);
            }
        }
    }

    #[test]
    fn hemisphere_consistency() {
        let a = DQuat::from_rotation_y(0.1);
        let mut v = vec![a, -DQuat::from_rotation_y(0.2), DQuat::from_rotation_y(0.3)];
        make_hemisphere_consistent(&mut v);
        assert!(v.windows(2).all(|w| w[0].dot(w[1]) >= 0.0));
        assert!(close(v[1], DQuat::from_rotation_y(0.2)));
    }

    proptest! {
        #[test]
        fn euler_round_trip(order in 0usize..6, a in -3.1f64..3.1, b in -1.55f64..1.55, c in -3.1f64..3.1) {
            let order = EulerOrder::ALL[order];
            let q = euler_to_quat(order, [a, b, c]);
            let back = quat_to_euler(order, q);
            prop_assert!(close(euler_to_quat(order, back), q));
            // Away from gimbal lock the angles themselves come back.
            if b.abs() < 1.5 {
                for (x, y) in back.iter().zip([a, b, c]) {
                    prop_assert!((x - y).abs() < 1e-9, "{:?} {:?}", back, [a, b, c]);
                }
            }
        }

        #[test]
        fn any_quaternion_decomposes(order in 0usize..6, w in -1f64..1.0, x in -1f64..1.0, y in -1f64..1.0, z in -1f64..1.0) {
            let q = DQuat::from_xyzw(x, y, z, w);
            prop_assume!(q.length() > 1e-3);
            let q = q.normalize();
            let order = EulerOrder::ALL[order];
            prop_assert!(close(euler_to_quat(order, quat_to_euler(order, q)), q));
        }
    }
}
