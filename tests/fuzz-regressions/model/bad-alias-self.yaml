components: &a {x: *a}
