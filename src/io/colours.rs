//! The beans' colours, shared by every picture of a run: the recorder's Rerun points and the
//! PNG figures (`siloflow render`, `siloflow figure`). Always built (no feature needed).

/// Colour of a size class (RGBA): small beans amber, large beans green-blue, others grey.
pub fn class_colour(class: u16) -> [u8; 4] {
    match class {
        0 => [232, 170, 60, 255],
        1 => [70, 150, 190, 255],
        2 => [200, 90, 110, 255],
        _ => [160, 160, 160, 255],
    }
}

/// Colour of a stratum (the paper's two alternating shades).
pub fn stratum_colour(stratum: u8) -> [u8; 4] {
    match stratum {
        1 => [120, 70, 30, 255],
        _ => [235, 215, 160, 255],
    }
}

/// A bean's colour: its stratum's where it has one (`stratum` 1 or 2), else its class's.
pub fn bean_colour(class: u16, stratum: u8) -> [u8; 4] {
    if stratum == 0 {
        class_colour(class)
    } else {
        stratum_colour(stratum)
    }
}
