"""Chapter 7 of the thesis (l. 2877-3154) on a (simulated) ARMAR-IIIb: its data (`data`), figures
(`figures`), Rerun drawer (`scene`) and protocols (`table_7_*`, `fig_7_*`)."""
