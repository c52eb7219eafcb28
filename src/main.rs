fn main() {
    let d = gelcad::design::load_default(&[]);
    println!("{d:?}");
}
