fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mesh = meshfix::mesh::weld(&meshfix::io::read(path.as_ref()).unwrap()).mesh;
    let mut n = 0;
    let t = std::time::Instant::now();
    for _ in 0..100 { n += std::hint::black_box(meshfix::intersect::Bvh::new(&mesh)).node_count(); }
    eprintln!("{:.2} ms", t.elapsed().as_secs_f64() * 10.0);
    println!("{n}");
}
