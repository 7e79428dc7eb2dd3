x: &a [*a, *a]
components: {c: *a}
