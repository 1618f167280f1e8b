use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mesh = meshfix::mesh::weld(&meshfix::io::read(path.as_ref()).unwrap()).mesh;
    let none = meshfix::deadline::Deadline::none();
    for _ in 0..4 {
        let t = Instant::now();
        let n = meshfix::intersect::SelfIntersector::new(&mesh).all_pairs(&mesh, &none).unwrap().len();
        println!("{:.1} {n}", t.elapsed().as_secs_f64() * 1e3);
    }
}
