fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mesh = meshfix::mesh::weld(&meshfix::io::read(path.as_ref()).unwrap()).mesh;
    let mut n = 0;
    for _ in 0..60 {
        let si = meshfix::intersect::SelfIntersector::new(&mesh);
        n += std::hint::black_box(&si).all_pairs(&mesh, &meshfix::deadline::Deadline::none()).unwrap().len();
    }
    println!("{n}");
}
