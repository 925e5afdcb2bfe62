//! Box-downsamples a linear EXR by an integer factor (how a reference at W×H becomes the reference
//! at (W/n)×(H/n), DESIGN.md).
//!
//! `cargo run --release -p candela-examples --bin downsample_exr -- IN.exr N OUT.exr`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let [input, n, output] = a.as_slice() else {
        eprintln!("usage: downsample_exr IN.exr N OUT.exr");
        std::process::exit(2);
    };
    let n: u32 = n
        .parse()
        .map_err(|_| format!("N = '{n}' is not a positive whole number"))?;
    let (w, h, rgb) = candela_io::read_exr(input.as_ref())?;
    if n == 0 || w % n != 0 || h % n != 0 {
        return Err(format!("{input}: {w}x{h} is not divisible by {n}").into());
    }
    let (ow, oh, out) = candela_core::metrics::downsample_box(w, h, &rgb, n);
    candela_io::write_image(output.as_ref(), ow, oh, &out)?;
    println!("{input} ({w}x{h}) -> {output} ({ow}x{oh})");
    Ok(())
}
