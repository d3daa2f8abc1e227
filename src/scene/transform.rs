//! Transforms from the scene file's list of steps (translate, rotate, scale, matrix).

use glam::{Mat3, Mat4, Vec3};

use super::schema::{ScaleDesc, TransformOp};

/// Composes the steps so that the first listed is applied first.
pub fn compose(ops: &[TransformOp]) -> Mat4 {
    let mut m = Mat4::IDENTITY;
    for op in ops {
        let step = match op {
            TransformOp::Translate(t) => Mat4::from_translation(Vec3::from(*t)),
            TransformOp::Rotate { axis, angle } => {
                Mat4::from_axis_angle(Vec3::from(*axis).normalize(), angle.to_radians())
            }
            TransformOp::Scale(ScaleDesc::Uniform(s)) => Mat4::from_scale(Vec3::splat(*s)),
            TransformOp::Scale(ScaleDesc::PerAxis(s)) => Mat4::from_scale(Vec3::from(*s)),
            TransformOp::Matrix(rows) => Mat4::from_cols_array(rows).transpose(),
        };
        m = step * m;
    }
    m
}

/// Matrix for normals: inverse transpose of the linear part.
pub fn normal_matrix(m: &Mat4) -> Mat3 {
    Mat3::from_mat4(*m).inverse().transpose()
}

/// The scale factor of a similarity transform; `None` when it scales axes differently.
pub fn uniform_scale(m: &Mat4) -> Option<f32> {
    let s = m.to_scale_rotation_translation().0;
    let tol = 1e-5 * s.x.abs();
    ((s.x - s.y).abs() <= tol && (s.x - s.z).abs() <= tol).then_some(s.x.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_apply_in_listed_order() {
        let ops = [
            TransformOp::Scale(ScaleDesc::Uniform(2.0)),
            TransformOp::Translate([1.0, 0.0, 0.0]),
        ];
        let p = compose(&ops).transform_point3(Vec3::new(1.0, 1.0, 1.0));
        assert_eq!(p, Vec3::new(3.0, 2.0, 2.0));
        let rows = [
            1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        let p = compose(&[TransformOp::Matrix(rows)]).transform_point3(Vec3::ZERO);
        assert_eq!(p, Vec3::new(5.0, 0.0, 0.0));
    }
}
