//! Prints the operation count of every generated function of a spec.
fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "model-spec/racebike.toml".into());
    let spec = model_spec::load(&path).unwrap_or_else(|e| panic!("{e:?}"));
    let t = std::time::Instant::now();
    let g = codegen::generate(&spec, &path);
    let t1 = t.elapsed();
    let src = g.rust();
    let t2 = t.elapsed();
    print!("{}", g.summary());
    println!(
        "graph nodes {}; generate {:?}; +emit {:?}; {} lines",
        g.graph.len(),
        t1,
        t2,
        src.lines().count()
    );
    if let Some(out) = std::env::args().nth(2) {
        std::fs::write(out, src).unwrap();
    }
}
