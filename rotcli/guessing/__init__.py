"""``rotcli guess``: which convention a rotation file is in (issue 26; docs/guess.md).

Array level: :mod:`.candidates` (the conventions by column count, equivalents merged),
:mod:`.gyro` (each candidate's angular velocity against a gyro), :mod:`.against_ref`
(against a reference track after world alignment), :mod:`.ranking` (the ranking and the
decision rule), :mod:`.evidence` (what the data alone decide); file level: :mod:`.files`
(:class:`GuessJob`, :func:`guess_file`), :mod:`.report` (the table and the JSON).
"""
