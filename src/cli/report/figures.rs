//! The report's figures, drawn with plotters into SVG strings.

use plotters::coord::Shift;
use plotters::prelude::*;
use screwgrasp::allocate::Allocation;
use screwgrasp::problem::Problem;
use screwgrasp::{Real, Shape, Vector3};

type Fig = Result<String, String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("drawing a figure: {e}")
}

const ANALYTIC: RGBColor = RGBColor(214, 96, 77);
const OPTIMUM: RGBColor = RGBColor(67, 147, 195);
const CONE: RGBColor = RGBColor(253, 174, 97);
const OBJECT: RGBColor = RGBColor(210, 210, 210);

/// Friction usage per contact, analytic allocation against the optimum,
/// with the cone limit at 1. `None` (the analytic finger would pull) is
/// marked at the foot of its bar.
pub fn usage_bars(analytic: &[Option<Real>], optimum: &[Real]) -> Fig {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (560, 320)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let n = analytic.len().max(optimum.len());
        let top = analytic
            .iter()
            .flatten()
            .chain(optimum)
            .fold(1.6_f64, |a, b| a.max(*b * 1.1))
            .min(3.0);
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(-0.5..(n as Real - 0.5), 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 0.01 && i >= 0.0 {
                    format!("contact {i}")
                } else {
                    String::new()
                }
            })
            .y_desc("friction usage")
            .draw()
            .map_err(err)?;
        let bar = |i: usize, left: bool, v: Real, color: RGBColor| {
            let x0 = i as Real + if left { -0.38 } else { 0.02 };
            Rectangle::new([(x0, 0.0), (x0 + 0.36, v.min(top))], color.filled())
        };
        chart
            .draw_series(
                analytic
                    .iter()
                    .enumerate()
                    .filter_map(|(i, u)| u.map(|u| bar(i, true, u, ANALYTIC))),
            )
            .map_err(err)?
            .label("analytic allocation (closed forms)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], ANALYTIC.filled()));
        chart
            .draw_series(
                optimum
                    .iter()
                    .enumerate()
                    .map(|(i, u)| bar(i, false, *u, OPTIMUM)),
            )
            .map_err(err)?
            .label("optimum (cone program)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], OPTIMUM.filled()));
        chart
            .draw_series(
                analytic
                    .iter()
                    .enumerate()
                    .filter(|(_, u)| u.is_none())
                    .map(|(i, _)| {
                        Text::new(
                            "pulls",
                            (i as Real - 0.36, 0.08 * top),
                            ("sans-serif", 13).into_font(),
                        )
                    }),
            )
            .map_err(err)?;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(-0.5, 1.0), (n as Real - 0.5, 1.0)],
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(err)?
            .label("cone limit")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The 2-D convex hull of points (Andrew's monotone chain), counter-clockwise.
fn hull(mut pts: Vec<(Real, Real)>) -> Vec<(Real, Real)> {
    pts.retain(|p| p.0.is_finite() && p.1.is_finite());
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (Real, Real), a: (Real, Real), b: (Real, Real)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(Real, Real)> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<(Real, Real)> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Points on a shape's surface, enough for its projected outline.
fn surface_points(shape: &Shape) -> Vec<Vector3> {
    let sphere: Vec<Vector3> = (0..600)
        .map(|i| {
            let z = -1.0 + 2.0 * (i as Real + 0.5) / 600.0;
            let phi = i as Real * 2.399_963_229_728_653;
            let r = (1.0 - z * z).sqrt();
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect();
    match shape {
        Shape::Sphere { center, radius } => sphere.iter().map(|d| center + d * *radius).collect(),
        Shape::Ellipsoid {
            center,
            radii,
            rotation,
        } => sphere
            .iter()
            .map(|d| center + rotation * d.component_mul(radii))
            .collect(),
        Shape::Box {
            center,
            half_extents,
            rotation,
        } => (0..8)
            .map(|k| {
                let s = Vector3::new(
                    if k & 1 == 0 { -1.0 } else { 1.0 },
                    if k & 2 == 0 { -1.0 } else { 1.0 },
                    if k & 4 == 0 { -1.0 } else { 1.0 },
                );
                center + rotation * s.component_mul(half_extents)
            })
            .collect(),
        Shape::Cylinder {
            center,
            axis,
            radius,
            half_height,
        } => {
            let k = axis.into_inner();
            let e1 = k
                .cross(&if k.x.abs() < 0.6 {
                    Vector3::x()
                } else {
                    Vector3::y()
                })
                .normalize();
            let e2 = k.cross(&e1);
            (0..128)
                .map(|i| {
                    let a = (i % 64) as Real * std::f64::consts::TAU / 64.0;
                    let h = if i < 64 { -*half_height } else { *half_height };
                    center + (e1 * a.cos() + e2 * a.sin()) * *radius + k * h
                })
                .collect()
        }
    }
}

/// One orthographic view: coordinates `a`, `b` of the object frame.
struct View {
    a: usize,
    b: usize,
    name: &'static str,
}

fn draw_view(
    area: &DrawingArea<SVGBackend, Shift>,
    problem: &Problem,
    a: &Allocation,
    view: &View,
) -> Result<(), String> {
    let cs = problem.grasp.contacts();
    let p2 = |v: &Vector3| (v[view.a], v[view.b]);
    let outline: Vec<(Real, Real)> = problem
        .object
        .as_ref()
        .map(|s| hull(surface_points(s).iter().map(p2).collect()))
        .unwrap_or_default();
    // The extent: object, contacts, room for arrows and cones.
    let mut pts: Vec<(Real, Real)> = outline.clone();
    pts.extend(cs.iter().map(|c| p2(&c.position)));
    let (mut x0, mut x1, mut y0, mut y1) = (Real::MAX, Real::MIN, Real::MAX, Real::MIN);
    for (x, y) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let extent = (x1 - x0).max(y1 - y0).max(1e-9);
    let (cx, cy) = (0.5 * x0 + 0.5 * x1, 0.5 * y0 + 0.5 * y1);
    let half = 0.5 * extent * 1.6;
    let range = [cx - half, cx + half, cy - half, cy + half];
    if !range.iter().all(|v| v.is_finite()) || !(half > 0.0) {
        return Err("the grasp's coordinates are too large to draw".to_string());
    }
    let mut chart = ChartBuilder::on(area)
        .caption(view.name, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))
        .map_err(err)?;
    let axis = ["x [m]", "y [m]", "z [m]"];
    chart
        .configure_mesh()
        .x_desc(axis[view.a])
        .y_desc(axis[view.b])
        .x_labels(5)
        .y_labels(5)
        .draw()
        .map_err(err)?;
    if outline.len() >= 3 {
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                OBJECT.mix(0.6).filled(),
            )))
            .map_err(err)?;
    }
    // Friction cones of admissible contact forces: apex at the contact,
    // opening into the object along the normal.
    let cone_len = 0.3 * extent;
    for c in cs {
        let nu = c.normal.into_inner();
        let (e1, e2) = c.tangent_basis();
        let (mu, _) = c.model.limits(problem.task.friction_margin);
        let alpha = mu.atan();
        let apex = c.position;
        let rim: Vec<(Real, Real)> = (0..24)
            .map(|k| {
                let t = k as Real * std::f64::consts::TAU / 24.0;
                let d = nu * alpha.cos() + (e1 * t.cos() + e2 * t.sin()) * alpha.sin();
                p2(&(apex + d * (cone_len / alpha.cos().max(0.2))))
            })
            .chain(std::iter::once(p2(&apex)))
            .collect();
        if mu > 0.0 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    hull(rim),
                    CONE.mix(0.35).filled(),
                )))
                .map_err(err)?;
        } else {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![p2(&apex), p2(&(apex + nu * cone_len))],
                    CONE.stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    // The optimal forces, as arrows scaled to the largest.
    let fmax = a
        .contacts()
        .iter()
        .map(|f| f.force.norm())
        .fold(0.0, Real::max);
    if fmax > 0.0 {
        for (c, f) in cs.iter().zip(a.contacts()) {
            let tip = c.position + f.force * (0.45 * extent / fmax);
            let (s, t) = (p2(&c.position), p2(&tip));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![s, t],
                    OPTIMUM.stroke_width(2),
                )))
                .map_err(err)?;
            let (dx, dy) = (t.0 - s.0, t.1 - s.1);
            let len = dx.hypot(dy);
            if len > 1e-3 * extent {
                let (ux, uy) = (dx / len, dy / len);
                let h = 0.05 * extent;
                let head = vec![
                    t,
                    (t.0 - h * ux + 0.5 * h * uy, t.1 - h * uy - 0.5 * h * ux),
                    (t.0 - h * ux - 0.5 * h * uy, t.1 - h * uy + 0.5 * h * ux),
                ];
                chart
                    .draw_series(std::iter::once(Polygon::new(head, OPTIMUM.filled())))
                    .map_err(err)?;
            }
        }
    }
    chart
        .draw_series(cs.iter().enumerate().map(|(i, c)| {
            let at = p2(&c.position);
            EmptyElement::at(at)
                + Circle::new((0, 0), 4, BLACK.filled())
                + Text::new(format!("{i}"), (6, -14), ("sans-serif", 13).into_font())
        }))
        .map_err(err)?;
    Ok(())
}

/// The grasp in two orthographic views (top: x-y, front: x-z): the object
/// outline, each contact's friction cone and the optimal force.
pub fn grasp_views(problem: &Problem, a: &Allocation) -> Fig {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (left, right) = root.split_horizontally(430);
        draw_view(
            &left,
            problem,
            a,
            &View {
                a: 0,
                b: 1,
                name: "top view (x-y)",
            },
        )?;
        draw_view(
            &right,
            problem,
            a,
            &View {
                a: 0,
                b: 2,
                name: "front view (x-z)",
            },
        )?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A named series of (contacts, µs) points with its fitted log-log slope.
pub struct Series<'a> {
    pub name: &'a str,
    pub points: Vec<(Real, Real)>,
    pub slope: Real,
}

/// Median solve time against the number of contacts, log-log.
pub fn scaling(series: &[Series]) -> Fig {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let all: Vec<(Real, Real)> = series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .collect();
        let (nx0, nx1) = all
            .iter()
            .fold((Real::MAX, Real::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (ty0, ty1) = all
            .iter()
            .fold((Real::MAX, Real::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(
                (nx0 * 0.9..nx1 * 1.1).log_scale(),
                (ty0 * 0.7..ty1 * 1.4).log_scale(),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(245, 245, 245))
            .x_desc("contacts")
            .y_desc("median solve time [µs]")
            .y_label_formatter(&|y| format!("{y:.0}"))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(err)?;
        for (
            k,
            Series {
                name,
                points: pts,
                slope,
            },
        ) in series.iter().enumerate()
        {
            let color = Palette99::pick(k * 3 + 1).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(err)?
                .label(format!("{name} (slope {slope:.2})"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A histogram of values (ratios), with `bins` bins over their range.
pub fn histogram(values: &[Real], bins: usize, x_desc: &str) -> Fig {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 360)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let lo = values.iter().copied().fold(Real::MAX, Real::min).min(1.0) * 0.95;
        let hi = values
            .iter()
            .copied()
            .fold(Real::MIN, Real::max)
            .max(lo + 1e-3)
            * 1.05;
        let width = (hi - lo) / bins as Real;
        let mut counts = vec![0usize; bins];
        for v in values {
            let k = (((v - lo) / width) as usize).min(bins - 1);
            counts[k] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1) as Real * 1.15;
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("grasps")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(counts.iter().enumerate().map(|(k, c)| {
                let x0 = lo + k as Real * width;
                Rectangle::new(
                    [(x0, 0.0), (x0 + width * 0.92, *c as Real)],
                    OPTIMUM.filled(),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(1.0, 0.0), (1.0, top)],
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Grouped bars: for each label, one bar per series (name, values).
pub fn grouped(labels: &[String], series: &[(&str, Vec<Real>)], y_desc: &str) -> Fig {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 360)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let n = labels.len();
        let top = series
            .iter()
            .flat_map(|s| s.1.iter())
            .fold(0.0_f64, |a, b| a.max(*b))
            * 1.2;
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(n as Real - 0.5), 0.0..top.max(1e-9))
            .map_err(err)?;
        let names = labels.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&move |x| {
                let i = x.round();
                if (x - i).abs() < 0.01 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(y_desc)
            .draw()
            .map_err(err)?;
        let m = series.len().max(1) as Real;
        for (k, (name, values)) in series.iter().enumerate() {
            let color = [OPTIMUM, ANALYTIC, CONE][k % 3];
            let w = 0.8 / m;
            chart
                .draw_series(values.iter().enumerate().map(|(i, v)| {
                    let x0 = i as Real - 0.4 + k as Real * w;
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.95, *v)], color.filled())
                }))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
