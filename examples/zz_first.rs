use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mesh = meshfix::mesh::weld(&meshfix::io::read(path.as_ref()).unwrap()).mesh;
    let none = meshfix::deadline::Deadline::none();
    for _ in 0..3 {
        let t = Instant::now();
        let (bvh, rings) = rayon::join(|| meshfix::intersect::Bvh::new(&mesh), || meshfix::intersect::star::Rings::new(&mesh));
        let t1 = t.elapsed().as_secs_f64();
        let p = meshfix::intersect::patch::Patches::new(&mesh, &bvh, &rings);
        let t2 = t.elapsed().as_secs_f64();
        let skip = p.certify(&mesh, &bvh);
        let t3 = t.elapsed().as_secs_f64();
        let stars = rings.lazy(&mesh.positions);
        let n = bvh.self_pairs(|f, g| { let (a, b) = (mesh.faces[f as usize], mesh.faces[g as usize]);
            for v in a { if (v == b[0] || v == b[1] || v == b[2]) && stars.get(v) { return false; } }
            meshfix::intersect::tri_tri::faces_intersect(&mesh.positions, a, b) }, &skip, false, &none).unwrap().len();
        let t4 = t.elapsed().as_secs_f64();
        let t0 = Instant::now();
        drop(stars); drop((bvh, rings, p, skip));
        println!("build+rings {:.1} adj {:.1} certify {:.1} traverse {:.1} total {:.1} drop {:.1} n {}", t1*1e3, (t2-t1)*1e3, (t3-t2)*1e3, (t4-t3)*1e3, t4*1e3, t0.elapsed().as_secs_f64()*1e3, n);
    }
}
