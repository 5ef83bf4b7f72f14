fn broken( -> f32 {
    return 1.0
}
