//! Transforms from the scene file's list of steps (translate, rotate, scale, matrix), and
//! their checks: every step must keep a shape a shape.
//!
//! | step | accepted | why |
//! |---|---|---|
//! | `rotate.axis` | nonzero | a zero axis has no direction (a NaN matrix: the shape vanishes) |
//! | `scale`, `matrix` | nonsingular, finite | a shape of zero volume vanishes |
//! | the composed list | finite | an overflowing product moves vertices to infinity |

use anyhow::{Result, bail};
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

/// Checks every step of a transform list (the table above); `field` names the list in
/// messages (`transform`, `world`, `meshes.NAME.transform`).
pub fn check(ops: &[TransformOp], field: &str) -> Result<()> {
    for (k, op) in ops.iter().enumerate() {
        match op {
            TransformOp::Rotate { axis, .. } if Vec3::from(*axis).length_squared() == 0.0 => {
                bail!(
                    "field `{field}[{k}].rotate.axis` is {axis:?}: a rotation axis must be nonzero"
                )
            }
            TransformOp::Scale(s) => {
                let v = match s {
                    ScaleDesc::Uniform(s) => Vec3::splat(*s),
                    ScaleDesc::PerAxis(s) => Vec3::from(*s),
                };
                if v.abs().min_element() == 0.0 {
                    bail!("field `{field}[{k}].scale` is {v:?}: a scale of 0 collapses the shape");
                }
            }
            TransformOp::Matrix(rows) => {
                let m = Mat3::from_mat4(compose(std::slice::from_ref(op)));
                if m.determinant() == 0.0 || !m.is_finite() {
                    bail!("field `{field}[{k}].matrix` is singular or not finite: {rows:?}");
                }
            }
            _ => {}
        }
    }
    if !compose(ops).is_finite() {
        bail!("field `{field}`: the composed transform overflows (not finite)");
    }
    Ok(())
}

/// The scale factor of a similarity transform; an error naming the problem when it is
/// singular, not finite, or scales axes differently (column lengths compared in f64, so a
/// uniform 1e30 is not mistaken for a non-uniform one), or scales beyond the coordinate range.
pub fn uniform_scale(m: &Mat4) -> Result<f32> {
    if !m.is_finite() {
        bail!("the transform is not finite");
    }
    let l = Mat3::from_mat4(*m).as_dmat3();
    let s = [l.x_axis.length(), l.y_axis.length(), l.z_axis.length()];
    if s.contains(&0.0) || l.determinant() == 0.0 {
        bail!("the transform scales by 0 (singular): the scene would collapse to a point");
    }
    let tol = 1e-5 * s[0];
    if (s[0] - s[1]).abs() > tol || (s[0] - s[2]).abs() > tol {
        bail!("the transform must scale uniformly, but scales the axes by {s:?}");
    }
    let limit = crate::limits::COORD_LIMIT;
    if s[0] > limit as f64 {
        bail!(
            "the transform scales by {:e}, which puts the scene beyond the coordinate range ±{limit:e}",
            s[0]
        );
    }
    // glam's f32 scale where it is finite (what sphere radii always used: bit-identical).
    let f = m.to_scale_rotation_translation().0.x.abs();
    Ok(if f.is_finite() && f > 0.0 {
        f
    } else {
        s[0] as f32
    })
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

    #[test]
    fn degenerate_steps_are_refused_by_field() {
        let zero_axis = [TransformOp::Rotate {
            axis: [0.0; 3],
            angle: 45.0,
        }];
        let e = check(&zero_axis, "transform").unwrap_err().to_string();
        assert!(e.contains("transform[0].rotate.axis"), "{e}");
        let zero_scale = [TransformOp::Scale(ScaleDesc::Uniform(0.0))];
        assert!(check(&zero_scale, "world").is_err());
        let fine = [TransformOp::Scale(ScaleDesc::Uniform(2.0))];
        assert!(check(&fine, "world").is_ok());
    }

    #[test]
    fn uniform_scale_names_singular_huge_and_non_uniform() {
        let e = |m: Mat4| uniform_scale(&m).unwrap_err().to_string();
        assert!(e(Mat4::from_scale(Vec3::ZERO)).contains("scales by 0"));
        assert!(e(Mat4::from_scale(Vec3::splat(1e30))).contains("coordinate range"));
        assert!(e(Mat4::from_scale(Vec3::new(1.0, 2.0, 1.0))).contains("uniformly"));
        assert_eq!(
            uniform_scale(&Mat4::from_scale(Vec3::splat(2.0))).unwrap(),
            2.0
        );
    }
}
