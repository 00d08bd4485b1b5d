"""Running controllers: the reference loop, the batch engine, outcomes, imperfections,
scenarios and the registries."""
