"""Numbers of the thesis that several protocols of the study read."""

# Table 6.1 (l. 2806-2827): precision levels (mm) and the thesis's pairs (n_s, n_d) of samples
# that reach them, single network and decomposition; Fig. 6.12 and Table 6.1 check their ratio.
THESIS_TABLE = {1100: (1, 2), 760: (16, 10), 520: (576, 32), 390: (864, 40), 270: (1296, 52),
                140: (2916, 105), 40: (8748, 162), 30: (11664, 225), 20: (20736, 300),
                10: (36864, 400), 4.2: (65536, 512), 1.3: (200000, 945), 0.3: (390625, 1250)}
LEVELS = tuple(THESIS_TABLE)

# Why the offline decomposition's claims on a uniform lattice cannot fail (Figs 6.11-6.13,
# Table 6.1): the companions that can fail compare absolute sample counts with the thesis's.
IDENTITY = ("lattice interpolation of a product is the product of the parts' "
            "interpolants: with k nodes per joint the single network (k^d samples) and the "
            "decomposition (m·k^(d/m)) predict the same, so at equal k their errors are equal "
            "and ln(n_s) / ln(n_d / m) = d / (d/m) = m at every precision")
