"""The application: what stands above the protocols and reads all of them. The command line
(`cli`, also `python -m suite`), the report over every protocol's run (`report`), the recording
viewer commands (`viewer`) and the speed benches (`bench`, `make bench`). Nothing below imports
this package; it is the one part of `suite` that imports `protocols`."""
