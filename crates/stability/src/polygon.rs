//! Convex polygons in the tray plane: hull, area, and where a ray leaves.

/// Numerical slack (m) for "on the boundary" tests.
pub(crate) const BOUNDARY_TOLERANCE: f64 = 1e-12;

/// A convex polygon, vertices counter-clockwise, no repeated points.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<[f64; 2]>,
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

impl ConvexPolygon {
    /// The convex hull of `points` (Andrew's monotone chain).
    pub fn hull(points: &[[f64; 2]]) -> Self {
        let mut pts = points.to_vec();
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        pts.dedup();
        if pts.len() < 3 {
            return Self { vertices: pts };
        }
        let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
        for &p in &pts {
            while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        let lower = hull.len() + 1;
        for &p in pts.iter().rev().skip(1) {
            while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
        Self { vertices: hull }
    }

    /// The vertices, counter-clockwise (m).
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// The enclosed area (m^2).
    pub fn area(&self) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|i| {
                let a = self.vertices[i];
                let b = self.vertices[(i + 1) % n];
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            * 0.5
    }

    /// The smallest signed distance from `point` to an edge line, positive
    /// inside (m). Negative means outside.
    pub fn inset(&self, point: [f64; 2]) -> f64 {
        let n = self.vertices.len();
        if n < 3 {
            return f64::NEG_INFINITY;
        }
        (0..n)
            .map(|i| {
                let a = self.vertices[i];
                let b = self.vertices[(i + 1) % n];
                let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                cross(a, b, point) / len
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// How far the ray from `point` (inside) along the unit vector
    /// `direction` runs before it leaves the polygon (m).
    pub fn exit_distance(&self, point: [f64; 2], direction: [f64; 2]) -> f64 {
        let n = self.vertices.len();
        let mut best = f64::INFINITY;
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            // Outward normal of a counter-clockwise edge.
            let normal = [b[1] - a[1], a[0] - b[0]];
            let towards = normal[0] * direction[0] + normal[1] * direction[1];
            if towards > 0.0 {
                let gap = normal[0] * (a[0] - point[0]) + normal[1] * (a[1] - point[1]);
                best = best.min((gap / towards).max(0.0));
            }
        }
        if best.is_finite() {
            best
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_hull_area_and_rays() {
        let pts = [
            [1.0, 1.0],
            [-1.0, 1.0],
            [-1.0, -1.0],
            [1.0, -1.0],
            [0.0, 0.0],
            [0.5, 0.2],
        ];
        let square = ConvexPolygon::hull(&pts);
        assert_eq!(square.vertices().len(), 4);
        assert!((square.area() - 4.0).abs() < 1e-15);
        assert!((square.inset([0.0, 0.0]) - 1.0).abs() < 1e-15);
        assert!(square.inset([2.0, 0.0]) < 0.0);
        let d = 30f64.to_radians();
        let exit = square.exit_distance([0.0, 0.0], [d.cos(), d.sin()]);
        assert!((exit - 1.0 / d.cos()).abs() < 1e-15);
        let diag = std::f64::consts::FRAC_1_SQRT_2;
        let exit = square.exit_distance([0.0, 0.0], [diag, diag]);
        assert!((exit - 2f64.sqrt()).abs() < 1e-15);
    }
}
