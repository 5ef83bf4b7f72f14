fn wrong() -> f32 {
    return 1u;
}
