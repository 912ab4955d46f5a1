"""What a plan leaves behind, written from plain values (a robot, a trajectory, arrays, dicts),
never from the pipeline's own objects: the files on disk (:mod:`.files`: the program, the CSV,
the plot, ``plan.json``, the log, all or nothing) and the MCAP log for Foxglove, written by
:mod:`.mcap_log` (its schema files are package data in ``schemas/``, its JSON numbers rendered
by :mod:`.fixed_json`, its records laid out a block of messages at a time by :mod:`.mcap_batch`,
the same bytes as the ``mcap`` library's writer) and read back by :mod:`.mcap_read`."""
