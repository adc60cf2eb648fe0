//! The host's cost of sorting a frame's tiles (`render::tiles`): the seed's
//! view at three sizes, the median of 9 sorts each, with how many tiles
//! fall in each run. `cargo run --release --example sort_tiles`.

use marcher::render::tiles::TileList;
use marcher::render::FromScene;
use marcher::render::{CompiledScene, Params, DEFAULT_WORKGROUP};
use marcher::scene::Scene;

fn main() -> anyhow::Result<()> {
    let scene = Scene::seed();
    let sorting = CompiledScene::new(&scene)?.sorting;
    for [w, h] in [[640, 360], [1920, 1080], [3840, 2160]] {
        let params = Params::from_scene(&scene, 1.0).tile([0, 0], [w, h]);
        let mut ms = Vec::new();
        let mut list = TileList::default();
        for _ in 0..9 {
            let t = std::time::Instant::now();
            list = TileList::sorted(&params, sorting, [w, h], DEFAULT_WORKGROUP);
            ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
        ms.sort_by(f64::total_cmp);
        println!(
            "{w}x{h}: {:.2} ms; {} tiles: {} see a box, {} only the floor with shadow rays that may meet one, {} with none, {} nothing",
            ms[4],
            list.tiles.len(),
            list.boxes,
            list.shadowed - list.boxes,
            list.marched - list.shadowed,
            list.empty()
        );
    }
    Ok(())
}
