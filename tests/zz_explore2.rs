use footplant::model::Model;
use footplant::pipeline::{self, DetectOptions};
use footplant::take::{self, Role};
use std::path::Path;

#[test]
fn explore2() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/mocap/bandai");
    let model = Model::embedded();
    for name in [
        "dataset-1_dash_active_001.bvh",
        "dataset-1_run_active_001.bvh",
        "dataset-1_walk_normal_001.bvh",
        "dataset-1_dash_normal_001.bvh",
    ] {
        let take = take::read(&root.join(name), &Default::default()).unwrap();
        let det = pipeline::detect(&take, &model, &DetectOptions::default()).unwrap();
        let g = det.analysis.ground;
        let mut ys = vec![];
        let mut hs = vec![];
        let (mut zmin, mut zmax) = (f64::MAX, f64::MIN);
        for f in 0..take.n_frames() {
            for r in [Role::LeftToe, Role::RightToe] {
                let p = take.pos(f, take.joint(r).unwrap());
                ys.push(p[1]);
                hs.push(g.plane.height(p));
                zmin = zmin.min(p[2]);
                zmax = zmax.max(p[2]);
            }
        }
        ys.sort_by(f64::total_cmp);
        hs.sort_by(f64::total_cmp);
        println!("{name}: names {:?} toe={} plane n={:?} d={:.4} src={:?} resid={:.4} inl={:.2} tilt={:.2} ymin={:.4} y5={:.4} ymed={:.4} h5={:.4} hmin={:.4} zrange={:.2}",
          &take.joint_names[take.joint(Role::LeftToe).unwrap()], take.joint(Role::LeftToe).unwrap(), g.plane.normal, g.plane.d, g.source, g.residual_m, g.inlier_fraction, g.tilt_from_skeleton_deg,
          ys[0], ys[ys.len()/20], ys[ys.len()/2], hs[hs.len()/20], hs[0], zmax-zmin);
        let a = pipeline::analyse(
            &take,
            &footplant::denoise::FilterSettings {
                kind: footplant::denoise::FilterKind::None,
                ..Default::default()
            },
        )
        .unwrap();
        println!(
            "   unfiltered plane {:?} d={:.4} resid={:.4}",
            a.ground.plane.normal, a.ground.plane.d, a.ground.residual_m
        );
    }
}
