cable:
  segments: twenty
