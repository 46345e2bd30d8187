<?xml version="1.0"?>
<!-- cppcheck suppressions of sparky-dyn (tests/lint/lint.mk passes this file with
     suppress-xml).  Every entry says why; prefer an inline "cppcheck-suppress ID" comment at the
     site, by the file's owner. -->
<suppressions>
  <!-- System headers are not given to cppcheck (it would parse glibc and SUNDIALS and take
       minutes); their absence is not a finding. -->
  <suppress><id>missingIncludeSystem</id></suppress>
  <!-- cppcheck's "information" reports about its own configuration search. -->
  <suppress><id>checkersReport</id></suppress>
  <!-- Not every suppression above fires on every part of the tree. -->
  <suppress><id>unmatchedSuppression</id></suppress>
</suppressions>
