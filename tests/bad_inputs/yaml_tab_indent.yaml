cable:
	length: 12
