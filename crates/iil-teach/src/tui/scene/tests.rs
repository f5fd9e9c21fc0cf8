//! Scenes drawn into a buffer: shapes fill the cells their world positions map to, pictures
//! become half blocks of their pixels' colours, actions become arrows along their axes.

use iil_envs::{
    Action, Image,
    scene::{ActionAxis, Rgba, Scene, ViewBox},
};
use ratatui::{buffer::Buffer, layout::Rect, style::Color};

use super::{Arrows, Viewport, draw};

const RED: Rgba = Rgba::rgb(200, 0, 0);
const WHITE: Color = Color::Rgb(255, 255, 255);

/// The square from (0, 0) to (side, side).
fn square(side: f32) -> ViewBox {
    ViewBox {
        x0: 0.0,
        y0: 0.0,
        x1: side,
        y1: side,
    }
}

/// A 10 × 10 world on white, shown in 20 × 10 cells: 40 × 40 dots of 0.25.
fn square_world() -> (Scene, Rect) {
    (
        Scene::new(square(10.0), Rgba::rgb(255, 255, 255)),
        Rect::new(0, 0, 20, 10),
    )
}

/// The cell showing the world point `p` of the square world.
fn cell_at(p: [f64; 2]) -> (u16, u16) {
    ((p[0] / 0.5) as u16, ((10.0 - p[1]) / 1.0) as u16)
}

fn drawn(scene: &Scene, arrows: &[Arrows], area: Rect) -> Buffer {
    let mut buf = Buffer::empty(area);
    draw(scene, arrows, area, &mut buf);
    buf
}

/// The cells with dots in `color`.
fn cells_of(buf: &Buffer, color: Color) -> Vec<(u16, u16)> {
    let area = buf.area;
    (area.top()..area.bottom())
        .flat_map(|y| (area.left()..area.right()).map(move |x| (x, y)))
        .filter(|&p| buf[p].fg == color && buf[p].symbol() != " ")
        .collect()
}

#[test]
fn viewports_keep_proportions_and_contain_the_region() {
    for area in [
        Rect::new(0, 0, 100, 30),
        Rect::new(0, 0, 40, 40),
        Rect::new(3, 2, 10, 3),
    ] {
        let v = Viewport::fit([-1.0, 3.0], [0.0, 1.0], area);
        assert!(v.x[0] <= -1.0 && v.x[1] >= 3.0 && v.y[0] <= 0.0 && v.y[1] >= 1.0);
        let per_x = (v.x[1] - v.x[0]) / (f64::from(area.width) * 2.0);
        let per_y = (v.y[1] - v.y[0]) / (f64::from(area.height) * 4.0);
        assert!((per_x - per_y).abs() < 1e-12, "{v:?}");
    }
}

#[test]
fn filled_shapes_cover_their_cells_on_the_background() {
    let (mut scene, area) = square_world();
    scene.polygon(0, vec![[2.0, 2.0], [4.0, 2.0], [4.0, 4.0], [2.0, 4.0]], RED);
    scene.circle(0, [7.0, 7.0], 1.0, Rgba::rgb(0, 0, 200));
    let buf = drawn(&scene, &[], area);
    let red = cells_of(&buf, Color::Rgb(200, 0, 0));
    // Inside the square every dot is set; the square spans cells 4..8 × 6..8.
    assert_eq!(buf[cell_at([3.0, 3.0])].symbol(), "⣿");
    assert!(
        red.iter()
            .all(|&(x, y)| (4..=8).contains(&x) && (5..=8).contains(&y)),
        "{red:?}"
    );
    let blue = cells_of(&buf, Color::Rgb(0, 0, 200));
    assert!(blue.contains(&cell_at([7.0, 7.0])));
    assert!(
        blue.iter()
            .all(|&(x, y)| (11..=16).contains(&x) && (1..=4).contains(&y)),
        "{blue:?}"
    );
    assert_eq!(buf[(0, 0)].bg, WHITE);
    assert_eq!(buf[cell_at([3.0, 3.0])].bg, WHITE);
}

#[test]
fn an_upper_layer_is_drawn_over_a_lower_one() {
    let (mut scene, area) = square_world();
    let square = vec![[2.0, 2.0], [4.0, 2.0], [4.0, 4.0], [2.0, 4.0]];
    scene.polygon(1, square.clone(), Rgba::rgb(0, 200, 0));
    scene.polygon(0, square, RED);
    let buf = drawn(&scene, &[], area);
    assert_eq!(buf[cell_at([3.0, 3.0])].fg, Color::Rgb(0, 200, 0));
    assert!(cells_of(&buf, Color::Rgb(200, 0, 0)).is_empty());
}

#[test]
fn pictures_become_half_blocks_of_their_pixels() {
    // Two columns, four rows in two cells: each half cell takes the nearest row (1 and 3).
    let rgb: Vec<u8> = (0..8u8).flat_map(|i| [10 * i, 0, 0]).collect();
    let image = Image {
        height: 4,
        width: 2,
        rgb,
    };
    let mut scene = Scene::new(square(1.0), Rgba::rgb(0, 0, 0));
    scene.picture(0, [0.0, 0.0], [1.0, 1.0], image);
    let buf = drawn(&scene, &[], Rect::new(0, 0, 2, 1));
    let pixel = |col: u8, row: u8| Color::Rgb(10 * (2 * row + col), 0, 0);
    for (x, col) in [(0, 0), (1, 1)] {
        let c = &buf[(x, 0)];
        assert_eq!(
            (c.symbol(), c.fg, c.bg),
            ("▀", pixel(col, 1), pixel(col, 3))
        );
    }
}

#[test]
fn arrows_point_along_the_action_axes() {
    let (mut scene, area) = square_world();
    scene.actions = vec![
        ActionAxis {
            origin: [5.0, 5.0],
            direction: [-3.0, 0.0],
        },
        ActionAxis {
            origin: [5.0, 5.0],
            direction: [3.0, 0.0],
        },
    ];
    let blue = Color::Rgb(30, 90, 220);
    let centre = cell_at([5.0, 5.0]).0;
    for (action, right) in [(0, false), (1, true)] {
        let action = Action::Discrete(action);
        let arrows = [Arrows {
            action: &action,
            color: blue,
            width: 1,
        }];
        let cells = cells_of(&drawn(&scene, &arrows, area), blue);
        assert!(cells.len() >= 5, "{cells:?}");
        assert!(
            cells
                .iter()
                .all(|c| c.0 == centre || (c.0 > centre) == right),
            "{action:?}: {cells:?}"
        );
    }
}
