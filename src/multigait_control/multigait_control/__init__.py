"""multigait control: gait phase generator, observation builder, policy runner, selectors, nodes."""
