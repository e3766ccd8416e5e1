//! The paper's printed numbers, for `waiter reproduce` and the workspace
//! tests that compare against them. Units as printed: s, m, m/s, m/s^2,
//! m/s^3, rad.

/// Table I: `[J, A1, A2, V, S, Time-1 (divide and concur), Time-2
/// (optimization)]`, times to 3 decimals.
pub const TABLE_I: [[f64; 7]; 10] = [
    [13.993, 29.524, 39.512, 111.573, 931.040, 14.113, 14.113],
    [17.379, 18.734, 30.036, 51.912, 298.339, 9.400, 9.400],
    [15.612, 55.095, 73.073, 342.028, 3384.488, 19.445, 19.444],
    [14.283, 27.565, 30.816, 66.488, 471.026, 11.413, 11.413],
    [19.827, 57.953, 70.299, 249.257, 2524.689, 17.287, 17.286],
    [18.797, 61.521, 70.647, 265.525, 2137.765, 15.604, 15.604],
    [13.196, 28.042, 41.902, 133.057, 1077.500, 14.709, 14.708],
    [19.687, 41.873, 53.159, 143.541, 837.230, 11.311, 11.310],
    [15.271, 27.977, 47.733, 149.203, 1284.563, 15.318, 15.318],
    [10.680, 10.904, 14.949, 20.925, 114.303, 8.334, 8.332],
];

/// Rows of Table I (1-based) whose two printed columns differ (the paper
/// calls it numerical error).
pub const TABLE_I_DISAGREEING_ROWS: [usize; 5] = [3, 5, 7, 8, 10];

/// Table III: `(back angle, front angle, back acceleration, front
/// acceleration)` per trial (rad to 1e-4, m/s^2 to 1e-4).
pub const TABLE_III: [(f64, f64, f64, f64); 10] = [
    (0.0930, 0.0596, 0.9149, 0.5850),
    (0.0834, 0.0548, 0.8204, 0.5380),
    (0.0858, 0.0584, 0.8440, 0.5732),
    (0.0882, 0.0596, 0.8676, 0.5850),
    (0.0911, 0.0584, 0.8960, 0.5732),
    (0.0906, 0.0560, 0.8912, 0.5498),
    (0.0834, 0.0524, 0.8204, 0.5146),
    (0.0858, 0.0548, 0.8440, 0.5380),
    (0.0870, 0.0584, 0.8558, 0.5732),
    (0.0858, 0.0584, 0.8440, 0.5732),
];

/// Table III's "Average" row: back angle, front angle, back acceleration,
/// front acceleration. The front angle 0.0570 is not the mean of the
/// printed trials (0.05708).
pub const TABLE_III_AVERAGE: (f64, f64, f64, f64) = (0.0874, 0.0570, 0.8598, 0.5603);

/// Inputs of Tables IV and V: J = 9 m/s^3, V = 0.3 m/s, S = 0.4 m.
pub const EXPERIMENT: (f64, f64, f64) = (9.0, 0.3, 0.4);

/// Table IV (symmetric, A1 = A2): `(A, T01, T12, T34, total, remark)`;
/// durations to 3 decimals, totals to 5.
pub const TABLE_IV: [(f64, f64, f64, f64, f64, &str); 10] = [
    (0.3, 0.033, 0.967, 0.3, 2.36667, "Stable"),
    (0.35, 0.039, 0.818, 0.437, 2.22937, "Stable"),
    (0.4, 0.044, 0.706, 0.539, 2.12778, "Stable"),
    (0.42, 0.047, 0.668, 0.572, 2.09429, "Wobble"),
    (0.44, 0.049, 0.633, 0.603, 2.06404, "Wobble"),
    (0.46, 0.051, 0.601, 0.63, 2.03662, "Tip over"),
    (0.48, 0.053, 0.572, 0.655, 2.01167, "Tip over"),
    (0.5, 0.056, 0.544, 0.678, 1.98889, "Tip over"),
    (0.51, 0.057, 0.532, 0.688, 1.97824, "Tip over"),
    (0.52, 0.058, 0.519, 0.699, 1.96803, "Tip over"),
];

/// A row of Table V: `(A1, T01, T12, T34, T45, T56, total, remark)`.
pub type TableVRow = (f64, f64, f64, f64, f64, f64, f64, &'static str);

/// Table V (asymmetric, A2 = 0.4): `(A1, T01, T12, T34, T45, T56, total,
/// remark)`.
pub const TABLE_V: [TableVRow; 10] = [
    (0.55, 0.061, 0.484, 0.633, 0.044, 0.706, 2.03384, "Stable"),
    (0.62, 0.069, 0.415, 0.660, 0.044, 0.706, 2.00694, "Stable"),
    (0.64, 0.071, 0.398, 0.666, 0.044, 0.706, 2.00049, "Stable"),
    (0.68, 0.076, 0.366, 0.678, 0.044, 0.706, 1.98892, "Stable"),
    (0.70, 0.078, 0.351, 0.683, 0.044, 0.706, 1.98373, "Stable"),
    (0.72, 0.080, 0.337, 0.688, 0.044, 0.706, 1.97889, "Wobble"),
    (0.74, 0.082, 0.323, 0.692, 0.044, 0.706, 1.97437, "Wobble"),
    (0.75, 0.083, 0.317, 0.694, 0.044, 0.706, 1.97222, "Tip over"),
    (0.78, 0.087, 0.298, 0.700, 0.044, 0.706, 1.96620, "Tip over"),
    (0.80, 0.089, 0.286, 0.704, 0.044, 0.706, 1.96250, "Tip over"),
];

/// The headline: symmetric at 0.4 m/s^2 (s), asymmetric at 0.7 / 0.4 (s),
/// and the gain (percent).
pub const HEADLINE: (f64, f64, f64) = (2.12778, 1.98373, 6.8);
